"""Env-steps per second of SuspensionVectorEnv, and a per-step solve_ivp loop for scale.

    .venv/bin/python benchmarks/bench_env.py            # the table in BENCHMARKS.md
    .venv/bin/python benchmarks/bench_env.py --issue13  # every issue-13 figure, one run
    .venv/bin/python benchmarks/bench_env.py --n 1 64   # a subset
    .venv/bin/python benchmarks/bench_env.py --profile 4096 --configs paper

For each env (paper, iso) and N:

- ``physics``: `vehicle.quarter_car.step` alone on the same batch (the floor);
- ``steady``: `SuspensionVectorEnv.step` with random actions inside an episode
  (no episode ends, no road generation); ``steady/CPU-s`` the same per second
  of CPU time of all threads (robust to other jobs on a shared machine);
- ``with resets``: whole 1000-step episodes back to back, NEXT_STEP autoreset,
  so the time includes the reset step and the new roads of every episode;
  env-steps counted are transitions (N·1000 per episode);
- ``reset``: one reset of all N envs [ms].

``--features N`` times, at N envs and in one run, steady env steps and a reset of all N
with each sensor error (`actuation.sensors`) on against off, alternated round by round
(medians of CPU-time rates, so other jobs on the machine count little), as ratios to off.

``--load-study N`` (issue 13) times, at N envs and in one run, the physics kernel with
one thread, with all threads and with the thread policy of `vehicle.threads`
(``SUSPENSIONLAB_NUM_THREADS`` = 1, the core count, auto), and the env (steady, with
resets) under the policy, each as a ratio to the one-thread kernel; medians of repeated
chunks, not bests, since contention is what is measured. ``--hog`` runs a CPU hog
(``python -c "while True: pass"``, one core) during it, after waiting ``--settle``
seconds for the load average to see it.

``--policy N`` (issue 13) times steady env steps at N envs under the thread policy against
one thread, alternated chunks in one run, quiet and with a CPU hog started right before
(no settling: the policy must react to a new load within a few steps), and prints the
thread count of each of the first 12 steps after the hog started.

``--reset N`` (issue 13) times one reset of N envs (median of 3, wall and CPU of this
process) and the memory it needs: the peak allocated while building the env and making its
first reset, and what the env holds after it (``tracemalloc``: numpy's arrays), e.g. for
the ISO env's road rows; ``--reset-compare DIR`` runs the same on the source tree DIR in a
subprocess first (before/after in one run).

``--steady-cpu N`` (issue 13) times steady env steps and the physics kernel per CPU-second
at N envs, alternated (medians of 11 chunks of 40 steps; robust to other jobs);
``--steady-compare SRC`` runs the same on the source tree SRC first.

``--issue13`` prints, in one run, every throughput figure of issue 13 at N = 4096 (or
``--n``): the table above with each rate as a ratio to the physics kernel measured in the
same run and the issue's targets (paper env steady >= 10 M env-steps/s, ISO env with
resets >= 3 M, a reset of 4096 ISO envs <= 0.3 s), then the load study without and with
the CPU hog (threads 1 / all / auto; under load the policy must not fall below one thread),
then ``--policy`` (the policy against one thread with a fresh hog).

The first call of every kernel (numba compile or cache load) is excluded by
a warm-up. Times are the best of several runs (see `bench_vector`): the
machine is shared. Last, one env stepped the way the seed's authors do it:
`scipy.integrate.solve_ivp` (RK45, default tolerances) per 0.01 s step.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from suspensionlab.envs import SuspensionVectorEnv
from suspensionlab.roads import paper_iso_road
from suspensionlab.roads.paper import PAPER_DT
from suspensionlab.vehicle import PAPER, action_to_actuator, derivatives, quarter_car, threads
from suspensionlab.vehicle.threads import ENV_VAR


def _best(fn, repeat: int) -> tuple[float, float]:
    """Smallest wall time and smallest CPU time (all threads) of `repeat` calls [s].

    The machine is shared: the best run is the least disturbed one, and CPU time
    does not count the time other jobs held the cores.
    """
    wall = cpu = np.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def bench_vector(config: str, n: int, episodes: int, chunk: int = 50) -> dict[str, float]:
    """Rates [env-steps/s] and the reset time [s] of one config at n envs.

    steady and physics: best of the 19 chunks of `chunk` steps inside one episode;
    with resets: best of `episodes` whole episodes, each 1000 steps plus the
    autoreset step (a reset of all n envs with new roads).
    """
    env = SuspensionVectorEnv(n, config)
    steps = env.config.max_steps
    n_chunks = (steps - 10) // chunk
    pool = np.random.default_rng(0).uniform(-1, 1, (16, n, 2)).astype(np.float32)
    env.reset(seed=0)
    for k in range(3):                                  # warm-up: compile / cache load
        env.step(pool[k])
    env.reset(seed=1)

    def steady() -> None:
        for k in range(chunk):
            env.step(pool[k & 15])

    t_steady, cpu_steady = _best(steady, n_chunks)

    def episode() -> None:
        for k in range(steps):
            env.step(pool[k & 15])
        env.step(pool[0])                               # NEXT_STEP: the autoreset step

    env.reset(seed=2)
    t_episode = _best(episode, episodes)[0]
    t_reset = _best(lambda: env.reset(seed=3), 3)[0]

    state = np.zeros((n, 4))
    k_a = np.zeros(n)
    x_sub = np.zeros((n, env.config.substeps))
    quarter_car.step(state, k_a, k_a, x_sub, PAPER, env.config.dt)

    def physics() -> None:
        for _ in range(chunk):
            quarter_car.step(state, k_a, k_a, x_sub, PAPER, env.config.dt)

    t_physics = _best(physics, n_chunks)[0]
    return {"physics": n * chunk / t_physics, "steady": n * chunk / t_steady,
            "steady/cpu": n * chunk / cpu_steady, "with resets": n * steps / t_episode,
            "reset_ms": 1e3 * t_reset}


def profile_step(config: str, n: int, repeat: int = 300) -> dict[str, float]:
    """Time of one env step and of its parts [µs], mid-episode, best of 5 × `repeat` calls.

    The parts are timed on their own on the env's own arrays; "rest" is the
    step minus the parts (bookkeeping, checks, info, Python glue).
    """
    env = SuspensionVectorEnv(n, config)
    loop, m = env._batch.loop, env.config.substeps
    model = loop.model
    action = np.random.default_rng(0).uniform(-1, 1, (n, 2)).astype(np.float32)
    env.reset(seed=0)
    for _ in range(5):
        env.step(action)
    setting = model.actuator(action)
    window = loop._road_window()

    def per_call(fn) -> float:
        return 1e6 * _best(lambda: [fn() for _ in range(repeat)], 5)[0] / repeat

    parts = {
        "actuator (action map)": per_call(lambda: model.actuator(action)),
        "road window": per_call(loop._road_window),
        "model.step (physics)": per_call(
            lambda: model.step(loop.state, setting, window[:, :, :m], None, loop.dt)),
        "outputs (info)": per_call(lambda: model.outputs(loop.state, setting, loop.x_r, None)),
        "sensors": per_call(lambda: model.sensors(loop.state, setting)),
        "observation": per_call(loop.observe),
    }
    total = per_call(lambda: env.step(action))
    return {"step": total, **parts, "rest": total - sum(parts.values())}


def bench_solve_ivp(steps: int = 1000) -> float:
    """Steps/s of one car integrated by solve_ivp (RK45) per control step, as the authors do."""
    rng = np.random.default_rng(0)
    x_r = paper_iso_road("E", rng).height
    k_a, c_a = action_to_actuator(rng.uniform(-1, 1, (steps, 2)))
    y = np.array([x_r[0], x_r[0], 0.0, 0.0])
    t0 = time.perf_counter()
    for k in range(steps):
        def f(_t, z, k=k):
            return derivatives(z, k_a[k], c_a[k], x_r[k], PAPER)[0]
        y = solve_ivp(f, (0.0, PAPER_DT), y, method="RK45").y[:, -1]
    return steps / (time.perf_counter() - t0)


def _median_rate(fn, n_items: int, repeat: int) -> float:
    """Median over `repeat` calls of n_items / wall time [items/s]."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return n_items / float(np.median(times))


def load_study(config: str, n: int, chunk: int = 50, repeat: int = 15) -> dict[str, float]:
    """Rates [env-steps/s] at n envs: the kernel at 1 / all / auto threads, the env (steady and
    with resets) under the auto policy, and the share of the kernel's calls the policy ran
    on one thread."""
    env = SuspensionVectorEnv(n, config)
    steps, m = env.config.max_steps, env.config.substeps
    pool = np.random.default_rng(0).uniform(-1, 1, (16, n, 2)).astype(np.float32)
    state, k_a, x_sub = np.zeros((n, 4)), np.zeros(n), np.zeros((n, m))
    saved = os.environ.get(ENV_VAR)
    out: dict[str, float] = {}
    try:
        for label, setting in (("kernel 1", "1"), (f"kernel {os.cpu_count()}",
                                                   str(os.cpu_count())), ("kernel auto", None)):
            if setting is None:
                os.environ.pop(ENV_VAR, None)
            else:
                os.environ[ENV_VAR] = setting
            threads.reset_choices()
            quarter_car.step(state, k_a, k_a, x_sub, PAPER, env.config.dt)

            def physics() -> None:
                for _ in range(chunk):
                    quarter_car.step(state, k_a, k_a, x_sub, PAPER, env.config.dt)

            out[label] = _median_rate(physics, n * chunk, repeat)
        counts = threads.choice_counts()
        out["auto: 1 thread"] = counts.get(1, 0) / max(1, sum(counts.values()))
        env.reset(seed=0)
        for k in range(3):
            env.step(pool[k])
        env.reset(seed=1)

        def steady() -> None:
            for k in range(chunk):
                env.step(pool[k & 15])

        out["env steady"] = _median_rate(steady, n * chunk, min(repeat, (steps - 10) // chunk))

        def episode() -> None:
            for k in range(steps):
                env.step(pool[k & 15])
            env.step(pool[0])

        env.reset(seed=2)
        out["env with resets"] = _median_rate(episode, n * steps, 2)
        t0 = time.perf_counter()
        env.reset(seed=3)
        out["reset [s]"] = time.perf_counter() - t0
    finally:
        if saved is None:
            os.environ.pop(ENV_VAR, None)
        else:
            os.environ[ENV_VAR] = saved
    return out


def _start_hog() -> subprocess.Popen:
    """A one-core CPU hog (``python -c "while True: pass"``, nice 0)."""
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def policy_study(config: str, n: int, hog: bool, pairs: int = 15, chunk: int = 20
                 ) -> dict[str, object]:
    """The thread policy against one thread, steady env steps at n envs, with a CPU hog
    started (if `hog`) right before the measurement, with no settling time.

    The env first runs 60 steps under the policy (on a quiet machine it settles on the
    threads); then the hog starts and the first 12 steps under the policy are timed one by
    one (the thread count each ran on: the policy's reaction); then `pairs` chunks of
    `chunk` steps under the policy alternate with chunks on one thread
    (``SUSPENSIONLAB_NUM_THREADS=1``). Medians of the chunks' rates [env-steps/s].
    """
    env = SuspensionVectorEnv(n, config)
    pool = np.random.default_rng(0).uniform(-1, 1, (16, n, 2)).astype(np.float32)
    saved = os.environ.get(ENV_VAR)
    os.environ.pop(ENV_VAR, None)
    threads.reset_choices()
    proc = None
    try:
        env.reset(seed=0)
        for k in range(60):
            env.step(pool[k & 15])
        if hog:
            proc = _start_hog()
        first: list[int] = []
        for k in range(12):
            before = threads.choice_counts()
            env.step(pool[k & 15])
            after = threads.choice_counts()
            first.append(max(after, key=lambda t: after[t] - before.get(t, 0)))
        auto, one = [], []
        for _ in range(pairs):
            for rates, setting in ((auto, None), (one, "1")):
                if setting is None:
                    os.environ.pop(ENV_VAR, None)
                else:
                    os.environ[ENV_VAR] = setting
                t0 = time.perf_counter()
                for k in range(chunk):
                    env.step(pool[k & 15])
                rates.append(n * chunk / (time.perf_counter() - t0))
    finally:
        if proc is not None:
            proc.terminate()
            proc.wait()
        if saved is None:
            os.environ.pop(ENV_VAR, None)
        else:
            os.environ[ENV_VAR] = saved
    counts = threads.choice_counts()
    return {"policy": float(np.median(auto)), "1 thread": float(np.median(one)),
            "first steps": first, "share on 1 thread": counts.get(1, 0) / sum(counts.values())}


def run_policy_study(n: int, configs: list[str]) -> None:
    """Print the policy against one thread, without and with a fresh hog."""
    print(f"# thread policy against one thread, steady env steps, N = {n}; a hog (if any) "
          "started right before, no settling; medians of alternated chunks")
    print(f"{'env':<6} {'hog':<4} {'load':>5} {'policy':>10} {'1 thread':>10} {'ratio':>6} "
          f"{'on 1 thread':>11}  threads of the 12 steps after the hog started")
    for hog in (False, True):
        for config in configs:
            load = os.getloadavg()[0]
            r = policy_study(config, n, hog)
            print(f"{config:<6} {'yes' if hog else 'no':<4} {load:>5.2f} {r['policy']:>10.3g} "
                  f"{r['1 thread']:>10.3g} {r['policy'] / r['1 thread']:>6.2f} "
                  f"{r['share on 1 thread']:>10.0%}  {' '.join(map(str, r['first steps']))}",
                  flush=True)
    print(f"# load average at the end: {os.getloadavg()[0]:.2f}")


FEATURES = {
    "off": {},
    "sensor noise": {"sensor_noise": 0.003},
    "sensor delay 2": {"sensor_delay": 2},
    "sensor quantum": {"sensor_quantum": 0.001},
    "sensor bias": {"sensor_bias": 0.001},
    "all sensor errors": {"sensor_noise": 0.003, "sensor_delay": 2, "sensor_quantum": 0.001,
                          "sensor_bias": 0.001},
}
"""The env fields of each feature timed by ``--features``."""


def feature_study(config: str, n: int, rounds: int = 7, chunk: int = 50) -> None:
    """Steady env-steps per CPU-s and the reset time with each of `FEATURES`, alternated."""
    envs = {name: SuspensionVectorEnv(n, config, **kw) for name, kw in FEATURES.items()}
    pool = np.random.default_rng(0).uniform(-1, 1, (16, n, 2)).astype(np.float32)
    rates: dict[str, list[float]] = {name: [] for name in envs}
    resets: dict[str, list[float]] = {name: [] for name in envs}
    for env in envs.values():
        env.reset(seed=0)
        for k in range(3):
            env.step(pool[k])
    for r in range(rounds):
        for name, env in envs.items():
            env.reset(seed=r + 1)
            c0 = time.process_time()
            env.reset(seed=r + 1)
            resets[name].append(time.process_time() - c0)
            c0 = time.process_time()
            for k in range(chunk):
                env.step(pool[k & 15])
            rates[name].append(n * chunk / (time.process_time() - c0))
    base = float(np.median(rates["off"]))
    base_reset = float(np.median(resets["off"]))
    print(f"{config}, N = {n}: steady env-steps per CPU-s and reset CPU time, median of "
          f"{rounds} alternated rounds of {chunk} steps")
    print(f"{'feature':<20}{'steps/CPU-s':>12}{'vs off':>8}{'reset [ms]':>12}{'vs off':>8}")
    for name in envs:
        rate, reset = float(np.median(rates[name])), float(np.median(resets[name]))
        print(f"{name:<20}{rate:>12.3g}{rate / base:>8.2f}{1e3 * reset:>12.2f}"
              f"{reset / base_reset:>8.2f}", flush=True)


def run_load_study(n: int, configs: list[str], hog: bool, settle: float) -> None:
    """Print the load study's table (rates and ratios to the one-thread kernel)."""
    proc = None
    try:
        if hog:
            proc = _start_hog()
            print(f"# CPU hog pid {proc.pid}; waiting {settle:g} s for the load average",
                  flush=True)
            time.sleep(settle)
        print(f"# load average at the start: {os.getloadavg()[0]:.2f}; N = {n}; "
              f"{os.cpu_count()} cores; hog: {'yes' if hog else 'no'}")
        print(f"{'env':<6} {'what':<16} {'env-steps/s':>12} {'/ kernel 1':>10}")
        for config in configs:
            r = load_study(config, n)
            base = r["kernel 1"]
            for key, value in r.items():
                if key in ("auto: 1 thread", "reset [s]"):
                    print(f"{config:<6} {key:<16} {value:>12.3g}")
                else:
                    print(f"{config:<6} {key:<16} {value:>12.3g} {value / base:>10.2f}",
                          flush=True)
        print(f"# load average at the end: {os.getloadavg()[0]:.2f}")
    finally:
        if proc is not None:
            proc.terminate()
            proc.wait()


def reset_cost(config: str, n: int, repeat: int = 3) -> dict[str, float]:
    """One reset of n envs: median wall and CPU [s]; peak and held memory [MB] of building
    the env and its first reset."""
    import tracemalloc

    env = SuspensionVectorEnv(n, config)
    env.reset(seed=0)                                  # compile / cache load
    wall, cpu = [], []
    for r in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        env.reset(seed=100 + r)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    del env
    tracemalloc.start()
    env = SuspensionVectorEnv(n, config)
    env.reset(seed=7)
    held, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {"wall_s": float(np.median(wall)), "cpu_s": float(np.median(cpu)),
            "peak_mb": peak / 1e6, "held_mb": held / 1e6}


def run_reset(n: int, configs: list[str], compare: str | None) -> None:
    """Print reset time and memory (and those of another source tree, run first)."""
    if compare is not None:
        env = {**os.environ, "PYTHONPATH": str(Path(compare).resolve())}
        cmd = [sys.executable, str(Path(__file__).resolve()), "--reset", str(n), "--configs",
               *configs]
        print(f"# {compare}:", flush=True)
        subprocess.run(cmd, env=env, check=True)
        print("# this tree:", flush=True)
    for config in configs:
        r = reset_cost(config, n)
        print(f"{config:<6} N = {n}: reset {r['wall_s']:.3f} s wall, {r['cpu_s']:.3f} s CPU; "
              f"build + first reset peak {r['peak_mb']:.0f} MB, held {r['held_mb']:.0f} MB; "
              f"load {os.getloadavg()[0]:.1f}", flush=True)


def steady_cpu(config: str, n: int, rounds: int = 11, chunk: int = 40) -> tuple[float, float]:
    """Steady env-steps and kernel car-steps per CPU-s at n envs, alternated, medians."""
    env = SuspensionVectorEnv(n, config)
    env.reset(seed=0)
    pool = np.random.default_rng(0).uniform(-1, 1, (16, n, 2)).astype(np.float32)
    for k in range(3):
        env.step(pool[k])
    state, k_a = np.zeros((n, 4)), np.zeros(n)
    x_sub = np.zeros((n, env.config.substeps))
    quarter_car.step(state, k_a, k_a, x_sub, PAPER, env.config.dt)
    env_rates, kernel_rates = [], []
    for _ in range(rounds):
        c0 = time.process_time()
        for k in range(chunk):
            env.step(pool[k & 15])
        env_rates.append(n * chunk / (time.process_time() - c0))
        c0 = time.process_time()
        for _ in range(chunk):
            quarter_car.step(state, k_a, k_a, x_sub, PAPER, env.config.dt)
        kernel_rates.append(n * chunk / (time.process_time() - c0))
    return float(np.median(env_rates)), float(np.median(kernel_rates))


def run_steady_cpu(n: int, configs: list[str], compare: str | None) -> None:
    """Print steady env and kernel rates per CPU-s (and those of another tree, run first)."""
    if compare is not None:
        env = {**os.environ, "PYTHONPATH": str(Path(compare).resolve())}
        cmd = [sys.executable, str(Path(__file__).resolve()), "--steady-cpu", str(n),
               "--configs", *configs]
        print(f"# {compare}:", flush=True)
        subprocess.run(cmd, env=env, check=True)
        print("# this tree:", flush=True)
    for config in configs:
        e, k = steady_cpu(config, n)
        print(f"{config:<6} N = {n}: env steady {e:.3g} env-steps/CPU-s, kernel {k:.3g} "
              f"car-steps/CPU-s, ratio {e / k:.2f}; load {os.getloadavg()[0]:.1f}", flush=True)


TARGETS = {("paper", "steady"): 10e6, ("iso", "with resets"): 3e6}
"""Issue 13's throughput targets at N = 4096 on a quiet machine [env-steps/s]."""
RESET_TARGET_S = 0.3
"""Issue 13's target for one reset of 4096 ISO envs [s]."""


def run_issue13(n: int, configs: list[str], episodes: int, settle: float) -> None:
    """Every issue-13 figure in one run: rates and ratios to the kernel, targets, load study."""
    print(f"# issue 13 throughput, N = {n}; {os.cpu_count()} cores; "
          f"{ENV_VAR} = {os.environ.get(ENV_VAR, 'unset (auto)')}; "
          f"load average at the start: {os.getloadavg()[0]:.2f}", flush=True)
    print(f"{'env':<6} {'physics':>10} {'steady':>10} {'/ phys':>7} {'with resets':>11} "
          f"{'/ phys':>7} {'reset [s]':>9}   (env-steps/s)")
    verdicts = []
    for config in configs:
        r = bench_vector(config, n, episodes)
        print(f"{config:<6} {r['physics']:>10.3g} {r['steady']:>10.3g} "
              f"{r['steady'] / r['physics']:>7.2f} {r['with resets']:>11.3g} "
              f"{r['with resets'] / r['physics']:>7.2f} {r['reset_ms'] / 1e3:>9.3f}", flush=True)
        for (cfg, what), target in TARGETS.items():
            if cfg == config:
                verdicts.append(f"{config} {what} {r[what]:.3g} (target >= {target:.3g}, "
                                f"ratio to the kernel {r[what] / r['physics']:.2f})")
        if config == "iso":
            verdicts.append(f"iso reset {r['reset_ms'] / 1e3:.3f} s (target <= "
                            f"{RESET_TARGET_S:g} s)")
    print(f"# load average after the table: {os.getloadavg()[0]:.2f}")
    for v in verdicts:
        print(f"# {v}")
    for hog in (False, True):
        run_load_study(n, configs, hog, settle)
    run_policy_study(n, configs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[1, 64, 1024, 4096],
                        help="numbers of envs")
    parser.add_argument("--configs", nargs="+", default=["paper", "iso"],
                        help="env presets")
    parser.add_argument("--episodes", type=int, default=3,
                        help="timed episodes with resets, best kept")
    parser.add_argument("--profile", type=int, default=None, metavar="N",
                        help="only time the parts of one step at N envs (per --configs)")
    parser.add_argument("--load-study", type=int, default=None, metavar="N",
                        help="kernel threads 1 / all / auto and the env under the policy, at N")
    parser.add_argument("--features", type=int, default=None, metavar="N",
                        help="sensor errors on against off at N envs (per --configs)")
    parser.add_argument("--policy", type=int, default=None, metavar="N",
                        help="the thread policy against one thread at N, quiet and with a "
                             "fresh CPU hog")
    parser.add_argument("--hog", action="store_true",
                        help="with --load-study: run a one-core CPU hog meanwhile")
    parser.add_argument("--settle", type=float, default=60.0,
                        help="seconds to wait after starting the hog")
    parser.add_argument("--reset", type=int, default=None, metavar="N",
                        help="only the reset time and memory at N envs (per --configs)")
    parser.add_argument("--reset-compare", default=None, metavar="SRC",
                        help="with --reset: first the same on the source tree SRC")
    parser.add_argument("--steady-cpu", type=int, default=None, metavar="N",
                        help="steady env and kernel rates per CPU-s at N (per --configs)")
    parser.add_argument("--steady-compare", default=None, metavar="SRC",
                        help="with --steady-cpu: first the same on the source tree SRC")
    parser.add_argument("--issue13", action="store_true",
                        help="every issue-13 figure in one run (at the first --n if given, "
                             "else 4096)")
    args = parser.parse_args()
    if args.issue13:
        n = args.n[0] if "--n" in sys.argv else 4096
        run_issue13(n, args.configs, args.episodes, args.settle)
        return
    if args.policy is not None:
        run_policy_study(args.policy, args.configs)
        return
    if args.steady_cpu is not None:
        run_steady_cpu(args.steady_cpu, args.configs, args.steady_compare)
        return
    if args.reset is not None:
        run_reset(args.reset, args.configs, args.reset_compare)
        return
    if args.features is not None:
        for config in args.configs:
            feature_study(config, args.features)
        loadavg = Path("/proc/loadavg")
        if loadavg.exists():
            print(f"load average at the end: {' '.join(loadavg.read_text().split()[:3])}")
        return
    if args.load_study is not None:
        run_load_study(args.load_study, args.configs, args.hog, args.settle)
        return
    if args.profile is not None:
        for config in args.configs:
            parts = profile_step(config, args.profile)
            print(f"{config}, N = {args.profile}: " + ", ".join(
                f"{k} {v:.0f} µs ({100 * v / parts['step']:.0f} %)" if k != "step"
                else f"step {v:.0f} µs" for k, v in parts.items()))
        return
    print(f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"{'env':<6} {'N':>5} {'physics':>10} {'steady':>10} {'steady/CPU-s':>12} "
          f"{'with resets':>11} {'reset [ms]':>10}   (env-steps/s)")
    for config in args.configs:
        for n in args.n:
            r = bench_vector(config, n, args.episodes)
            print(f"{config:<6} {n:>5} {r['physics']:>10.3g} {r['steady']:>10.3g} "
                  f"{r['steady/cpu']:>12.3g} {r['with resets']:>11.3g} {r['reset_ms']:>10.1f}",
                  flush=True)
    print(f"solve_ivp RK45 per 0.01 s step, one env: {bench_solve_ivp():.3g} steps/s")
    loadavg = Path("/proc/loadavg")
    if loadavg.exists():
        print(f"load average at the end: {' '.join(loadavg.read_text().split()[:3])}")


if __name__ == "__main__":
    main()
