"""Step time of each vehicle's physics and env at one batch size, against the quarter car's.

    .venv/bin/python benchmarks/bench_vehicles.py [--n 4096] [--substeps 10] [--rounds 3]
    .venv/bin/python benchmarks/bench_vehicles.py --profile     # the env step's parts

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
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from suspensionlab.envs import SuspensionVectorEnv
from suspensionlab.roads.paper import PAPER_DT
from suspensionlab.vehicle import QuarterCar
from suspensionlab.vehicle.corner_car import FullCar, HalfCar

CONFIGS = {"quarter": "iso", "half": "half", "full": "full"}
"""Env config of each vehicle."""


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4096)
    ap.add_argument("--substeps", type=int, default=10)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--profile", action="store_true", help="only split one env step")
    args = ap.parse_args()
    threads = os.environ.get("SUSPENSIONLAB_NUM_THREADS", "auto")
    print(f"# N = {args.n}, {args.substeps} road samples per step, "
          f"SUSPENSIONLAB_NUM_THREADS={threads}, load {os.getloadavg()[0]:.2f}")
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
