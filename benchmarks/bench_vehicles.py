"""Step time of each vehicle's physics and env at one batch size, against the quarter car's.

    .venv/bin/python benchmarks/bench_vehicles.py [--n 4096] [--substeps 10] [--rounds 3]
    .venv/bin/python benchmarks/bench_vehicles.py --profile     # the env step's parts
    .venv/bin/python benchmarks/bench_vehicles.py --resets [--episodes 3] [--compare SRC]

Two measurements per vehicle (quarter, half, full), alternated over `rounds` rounds so
that every vehicle sees the same load:

- ``model.step``: the physics alone (the numba kernel with its argument handling) on N
  cars at rest with random settings and random road heights over `substeps` road
  samples per 0.01 s step (10 is the ISO env's);
- ``env.step``: `SuspensionVectorEnv(N, config)` (configs ``iso``, ``half``, ``full``:
  the envs behind QuarterCar-v0, HalfCar-v1 and FullCar-v1, 10 road sub-steps each)
  stepped mid-episode with random actions, info dict and all.

Each figure is the best of its rounds (each round the best of 5 × 10 calls) in wall
time and in CPU time of all threads (`time.process_time`); the CPU figure does not
count the time other jobs held the cores, so on a loaded machine it is the one to
compare (env-steps per CPU-second). The kernel's thread count follows
``SUSPENSIONLAB_NUM_THREADS`` (`vehicle.threads`). The ratio to the quarter car in the
same run is the figure to quote. ``--profile`` splits one env step into its parts (CPU time).

``--resets``: whole episodes of each vehicle's env (the env's default length, 1000 steps,
NEXT_STEP autoreset, random actions; ``full iso2``: the full car on two-track roads, see
`RESET_RUNS`; ``--rows`` picks), the rows alternated episode by episode, every
step timed (wall and CPU of all threads): ``with resets`` = N·max_steps / (the episode's
steps plus its autoreset step, which draws N new roads), ``between`` = the same without
the autoreset step (the refills of the held road rows stay in: they are part of an
episode), ``reset`` = the autoreset step alone; medians over the episodes. With
``--compare SRC`` the same runs on the source tree SRC and on this tree in subprocesses
taking turns (``--pairs`` times each), so that both see the same load: the before/after
ratio from one run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from suspensionlab.envs import SuspensionVectorEnv
from suspensionlab.roads.paper import PAPER_DT
from suspensionlab.vehicle import QuarterCar
from suspensionlab.vehicle.corner_car import FullCar, HalfCar

CONFIGS = {"quarter": "iso", "half": "half", "full": "full"}
"""Env config of each vehicle."""
RESET_RUNS = {**{name: (config, {}) for name, config in CONFIGS.items()},
              "full iso2": ("full", {"roads": ("iso2:B", "iso2:C", "iso2:D")})}
"""``--resets``: env config and overrides of each row; ``full iso2`` is the full car on
two-track roads (left and right wheel paths with the isotropic coherence) of the same
classes (FullCar-v1's own roads, iso:B–D, put one profile under both tracks)."""


def _best(fn, repeat: int = 5, calls: int = 10) -> tuple[float, float]:
    """Best wall and best CPU time of one call of `fn`, over `repeat` × `calls` calls [s]."""
    wall = cpu = float("inf")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(calls):
            fn()
        wall = min(wall, (time.perf_counter() - t0) / calls)
        cpu = min(cpu, (time.process_time() - c0) / calls)
    return wall, cpu


def physics_call(model, n: int, substeps: int):
    """A `model.step` call on n cars (compiled on the way)."""
    rng = np.random.default_rng(0)
    state = model.initial_state(np.zeros((n, model.n_corners)))
    setting = model.actuator(rng.uniform(-1, 1, (n, model.n_actuators)))
    x_r = rng.normal(0, 0.01, (n, model.n_corners, substeps))

    def call():
        model.step(state, setting, x_r, None, PAPER_DT)

    call()
    return call


def env_call(config: str, n: int):
    """A mid-episode `env.step` call of the vector env (warmed up)."""
    env = SuspensionVectorEnv(n, config)
    n_act = env.single_action_space.shape[0]
    pool = np.random.default_rng(0).uniform(-1, 1, (16, n, n_act)).astype(np.float32)
    env.reset(seed=0)
    k = [0]

    def call():
        if env._batch.loop.t[0] >= env.config.max_steps - 2:   # stay inside the episode
            env.reset(seed=k[0])
        env.step(pool[k[0] & 15])
        k[0] += 1

    for _ in range(3):
        call()
    return call


def profile(config: str, n: int, repeat: int = 50) -> dict[str, float]:
    """CPU time of one env step and of its parts [µs] (best of 5 × `repeat` calls); "rest"
    is the step minus the parts (bookkeeping, reward, checks, info, Python glue)."""
    env = SuspensionVectorEnv(n, config)
    loop, m = env._batch.loop, env.config.substeps
    model = loop.model
    action = np.random.default_rng(0).uniform(-1, 1, (n, model.n_actuators)).astype(np.float32)
    env.reset(seed=0)
    for _ in range(5):
        env.step(action)
    setting = model.actuator(action)
    window = loop._road_window()

    def per_call(fn) -> float:
        return 1e6 * _best(fn, 5, repeat)[1]

    parts = {
        "actuator": per_call(lambda: model.actuator(action)),
        "road window": per_call(loop._road_window),
        "model.step": per_call(
            lambda: model.step(loop.state, setting, window[:, :, :m], None, loop.dt)),
        "outputs": per_call(lambda: model.outputs(loop.state, setting, loop.x_r, None)),
        "sensors": per_call(lambda: model.sensors(loop.state, setting)),
        "observation": per_call(loop.observe),
    }
    total = per_call(lambda: env.step(action))
    return {"step": total, **parts, "rest": total - sum(parts.values())}


def episode_times(config: str, n: int, **overrides):
    """A warmed-up env of `config` (with `overrides`) at n envs, a function timing one whole
    episode (wall and CPU [s] of each of its max_steps steps and of the autoreset step after
    them) and max_steps."""
    env = SuspensionVectorEnv(n, config, **overrides)
    steps = env.config.max_steps
    n_act = env.single_action_space.shape[0]
    pool = np.random.default_rng(0).uniform(-1, 1, (16, n, n_act)).astype(np.float32)
    env.reset(seed=0)
    for k in range(3):                                 # compile / cache load
        env.step(pool[k])
    env.reset(seed=1)

    def episode() -> tuple[np.ndarray, np.ndarray]:
        wall, cpu = np.empty(steps + 1), np.empty(steps + 1)
        for k in range(steps + 1):                     # the last one: the autoreset step
            t0, c0 = time.perf_counter(), time.process_time()
            env.step(pool[k & 15])
            wall[k], cpu[k] = time.perf_counter() - t0, time.process_time() - c0
        return wall, cpu

    return episode, steps


def run_resets(n: int, episodes: int, rows: list[str]) -> dict[str, dict[str, float]]:
    """Per row of `RESET_RUNS`: M env-steps/s with resets and between them, wall and per
    CPU-s, and the autoreset step [s]; medians over `episodes` episodes, the rows taking
    turns."""
    runs = {name: episode_times(RESET_RUNS[name][0], n, **RESET_RUNS[name][1])
            for name in rows}
    per: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {name: [] for name in runs}
    for _ in range(episodes):
        for name, (episode, _) in runs.items():
            per[name].append(episode())
    out = {}
    for name, times in per.items():
        steps = runs[name][1]
        row = {}
        for clock, j in (("wall", 0), ("cpu", 1)):
            whole = np.median([t[j].sum() for t in times])
            between = np.median([t[j][:-1].sum() for t in times])
            row[f"with resets {clock}"] = n * steps / whole / 1e6
            row[f"between {clock}"] = n * steps / between / 1e6
            row[f"reset {clock}"] = float(np.median([t[j][-1] for t in times]))
        out[name] = row
    return out


def _print_resets(label: str, res: dict[str, dict[str, float]]) -> None:
    print(f"{label:<7} {'vehicle':<10} {'with resets':>11} {'between':>8} {'reset s':>8} "
          f"{'with/CPU-s':>10} {'between/CPU-s':>13} {'reset CPU-s':>11}   (M env-steps)")
    for name, r in res.items():
        print(f"{label:<7} {name:<10} {r['with resets wall']:>11.3f} {r['between wall']:>8.3f} "
              f"{r['reset wall']:>8.3f} {r['with resets cpu']:>10.3f} {r['between cpu']:>13.3f} "
              f"{r['reset cpu']:>11.3f}", flush=True)


def compare_resets(n: int, episodes: int, rows: list[str], src: str, pairs: int) -> None:
    """`run_resets` on the tree `src` ("before") and this one ("after") in turns, as
    subprocesses; the medians over all turns and the after/before ratios."""
    here = Path(__file__).resolve()
    trees = {"before": str(Path(src).resolve()), "after": str(here.parent.parent / "src")}
    got: dict[str, list[dict]] = {k: [] for k in trees}
    for p in range(pairs):
        for label, path in trees.items():
            env = {**os.environ, "PYTHONPATH": path}
            cmd = [sys.executable, str(here), "--resets", "--json", "--n", str(n),
                   "--episodes", str(episodes), "--rows", *rows]
            out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True)

            res = json.loads(out.stdout.strip().splitlines()[-1])
            got[label].append(res)
            print(f"# turn {p + 1} {label}: load {os.getloadavg()[0]:.2f}", flush=True)
            _print_resets(label, res)
    med = {label: {name: {k: float(np.median([r[name][k] for r in runs]))
                          for k in runs[0][name]} for name in runs[0]}
           for label, runs in got.items()}
    print(f"# medians over {pairs} turns of {episodes} episodes each")
    for label in trees:
        _print_resets(label, med[label])
    print(f"{'ratio':<7} {'vehicle':<10} {'with resets':>11} {'between':>8} {'reset s':>8} "
          f"{'with/CPU-s':>10} {'between/CPU-s':>13} {'reset CPU-s':>11}   (after / before)")
    for name in med["after"]:
        a, b = med["after"][name], med["before"][name]
        print(f"{'ratio':<7} {name:<10} "
              + " ".join(f"{a[k] / b[k]:>{w}.2f}" for k, w in (
                  ("with resets wall", 11), ("between wall", 8), ("reset wall", 8),
                  ("with resets cpu", 10), ("between cpu", 13), ("reset cpu", 11))))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4096)
    ap.add_argument("--substeps", type=int, default=10)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--profile", action="store_true", help="only split one env step")
    ap.add_argument("--resets", action="store_true",
                    help="whole episodes: rates with resets and between them")
    ap.add_argument("--episodes", type=int, default=3, help="with --resets: per vehicle")
    ap.add_argument("--compare", default=None, metavar="SRC",
                    help="with --resets: the source tree SRC against this one, in turns")
    ap.add_argument("--pairs", type=int, default=2, help="with --compare: turns of each")
    ap.add_argument("--rows", nargs="+", default=list(RESET_RUNS), choices=list(RESET_RUNS),
                    metavar="ROW", help=f"with --resets: of {', '.join(RESET_RUNS)}")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    threads = os.environ.get("SUSPENSIONLAB_NUM_THREADS", "auto")
    if args.resets and args.json:

        print(json.dumps(run_resets(args.n, args.episodes, args.rows)))
        return
    print(f"# N = {args.n}, {args.substeps} road samples per step, "
          f"SUSPENSIONLAB_NUM_THREADS={threads}, load {os.getloadavg()[0]:.2f}")
    if args.resets:
        if args.compare is not None:
            compare_resets(args.n, args.episodes, args.rows, args.compare, args.pairs)
        else:
            _print_resets("this", run_resets(args.n, args.episodes, args.rows))
        print(f"# load {os.getloadavg()[0]:.2f}")
        return
    if args.profile:
        for name, config in CONFIGS.items():
            parts = profile(config, args.n)
            print(f"{name}: " + ", ".join(f"{k} {v:.0f} µs" for k, v in parts.items()))
        print(f"# load {os.getloadavg()[0]:.2f}")
        return
    models = {"quarter": QuarterCar(), "half": HalfCar(), "full": FullCar()}
    calls = {}
    for name, model in models.items():
        calls[(name, "model.step")] = physics_call(model, args.n, args.substeps)
        calls[(name, "env.step")] = env_call(CONFIGS[name], args.n)
    best = {key: (float("inf"), float("inf")) for key in calls}
    for _ in range(args.rounds):
        for key, call in calls.items():
            wall, cpu = _best(call)
            best[key] = (min(best[key][0], wall), min(best[key][1], cpu))
    print(f"{'vehicle':<8} {'part':<11} {'wall ms':>8} {'M/s':>6} {'CPU ms':>8} {'M/CPU-s':>8}"
          f" {'× quarter (wall, CPU)':>22}")
    for (name, part), (wall, cpu) in best.items():
        w0, c0 = best[("quarter", part)]
        print(f"{name:<8} {part:<11} {wall * 1e3:8.2f} {args.n / wall / 1e6:6.2f} "
              f"{cpu * 1e3:8.2f} {args.n / cpu / 1e6:8.2f} {wall / w0:10.2f} {cpu / c0:10.2f}")
    print(f"# load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
