"""Car env throughput with each plant feature on against off, in one run (issue 11).

    .venv/bin/python benchmarks/bench_car_plant.py [--n 1024] [--rounds 5] [--vehicles half full]

For each vehicle, ``gymnasium.make_vec("suspensionlab/HalfCar-v1" | "FullCar-v1",
num_envs=N)`` stepping random actions, with: every feature off (the nominal kernel),
``nonlinear`` (the unilateral tyre and bump stops on every corner, `STOPS_AND_LIFT_OFF`),
``spread`` (payload+tyre+damper-wear drawn per episode: per-car parameter rows),
``force`` (the force actuator per corner, 2 kN) and ``all`` three. The variants take
turns within each round (best of 3 × 50 steps per turn), so they see the same load; the
ratio of each against off is the median over rounds. One process: the kernels compile
once (their compile time is printed), then only stepping is timed. Prints the load
average before and after.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

import gymnasium as gym
import numpy as np

import suspensionlab  # noqa: F401
from suspensionlab.vehicle.nonlinear import STOPS_AND_LIFT_OFF

VARIANTS = ("off", "nonlinear", "spread", "force", "all")
ENV_IDS = {"half": "suspensionlab/HalfCar-v1", "full": "suspensionlab/FullCar-v1"}


def make(vehicle: str, variant: str, n: int):
    base = gym.make_vec(ENV_IDS[vehicle], num_envs=2).unwrapped.config.params
    kw = {}
    if variant in ("nonlinear", "all"):
        kw["params"] = dataclasses.replace(base, nonlinear=STOPS_AND_LIFT_OFF)
    if variant in ("spread", "all"):
        kw["spread"] = "payload+tyre+damper-wear"
    if variant in ("force", "all"):
        kw["actuator_force_max"] = 2000.0
    env = gym.make_vec(ENV_IDS[vehicle], num_envs=n, **kw)
    env.reset(seed=0)
    return env


def steps_per_s(env, acts, steps: int = 50, best_of: int = 3) -> float:
    best = 1e9
    for _ in range(best_of):
        t0 = time.perf_counter()
        for i in range(steps):
            env.step(acts[i % len(acts)])
        best = min(best, (time.perf_counter() - t0) / steps)
    return env.num_envs / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--vehicles", nargs="+", default=["half", "full"], choices=list(ENV_IDS))
    args = ap.parse_args()
    print(f"load before: {os.getloadavg()}  N = {args.n}  "
          f"NUMBA_NUM_THREADS = {os.environ.get('NUMBA_NUM_THREADS', 'default')}")
    for vehicle in args.vehicles:
        envs, acts = {}, {}
        for v in VARIANTS:
            t0 = time.perf_counter()
            envs[v] = make(vehicle, v, args.n)
            a = envs[v].single_action_space.shape[0]
            acts[v] = np.random.default_rng(0).uniform(-1, 1, (50, args.n, a)).astype(np.float32)
            for i in range(3):                           # compile (first use) and warm up
                envs[v].step(acts[v][i])
            print(f"{vehicle} {v}: set-up and first steps {time.perf_counter() - t0:.1f} s")
        rates = {v: [] for v in VARIANTS}
        for _ in range(args.rounds):
            for v in VARIANTS:
                rates[v].append(steps_per_s(envs[v], acts[v]))
        off = rates["off"]
        for v in VARIANTS:
            ratio = statistics.median(r / o for r, o in zip(rates[v], off, strict=True))
            print(f"{vehicle} {v:10s} {statistics.median(rates[v]):12.0f} env-steps/s   "
                  f"ratio to off {ratio:.3f}")
    print(f"load after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
