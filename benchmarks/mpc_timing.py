"""OSQP solve time per control step of the preview MPC: one car, the paper hump, 1000 steps.

Usage: python benchmarks/mpc_timing.py [--horizon 50] [--preview 50] [--repeats 3]
    [--force-max F]
Prints median and 99th percentile of the solve time (OSQP's solve call; wall and this
thread's CPU time, whose tail on a busy machine is free of the scheduler's time slices)
and of the whole `act` call per step, and the QP status counts. `--force-max`: the fully
active force actuator |u| <= F [N] instead of the seed's (k_a, c_a).
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

from suspensionlab.controllers.mpc import MPC
from suspensionlab.roads.paper import paper_hump_road
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle import QuarterCar


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--horizon", type=int, default=50)
    ap.add_argument("--preview", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--force-max", type=float, default=None)
    a = ap.parse_args()
    car = None if a.force_max is None else QuarterCar(force_max=a.force_max)
    solve, cpu, total, status = [], [], [], Counter()
    for _ in range(a.repeats):
        mpc = MPC(horizon=a.horizon, n_preview=a.preview, force_max=a.force_max)
        t0 = time.perf_counter()
        rec = simulate(car, paper_hump_road(), mpc, steps=1000, dense=False)
        total.append((time.perf_counter() - t0) / 1000)
        solve += mpc.solve_times
        cpu += mpc.solve_cpu_times
        status.update(mpc.statuses)
    s, c = np.array(solve) * 1e3, np.array(cpu) * 1e3
    print(f"H = {a.horizon}, N = {a.preview}, force_max {a.force_max}, {len(s)} solves: "
          f"median {np.median(s):.3f} ms, p99 {np.percentile(s, 99):.3f} ms, max "
          f"{s.max():.3f} ms (CPU: median {np.median(c):.3f}, p99 "
          f"{np.percentile(c, 99):.3f}, max {c.max():.3f} ms); whole loop per step "
          f"{1e3 * np.median(total):.3f} ms; statuses {dict(status)}; "
          f"mean |v_b| {np.abs(rec.v_b).mean():.6f} m/s")


if __name__ == "__main__":
    main()
