"""CPU-s of one car APG iteration (`agents.apg.cars`): the passive pass, the actor's pass and
the backward pass through the differentiable closed loop (issue 24's figure: the full car,
64 roads × 10 s).

    .venv/bin/python benchmarks/bench_apg_car.py [--vehicle full] [--roads 64] [--steps 1000]
        [--substeps 1] [--iterations 3] [--engine both|adjoint|autograd]

For each engine (``adjoint``: `DifferentiableRollout.run`, `Rollout` and the reverse sweep;
``autograd``: `run_autograd`, the loop built op by op, as the trainer ran before the sweep;
``both``: one then the other in this process, the same iterations on the same roads) it
prints each iteration's process CPU time split into the passive pass (`objective_values`
without a graph), the actor's pass (with the graph), the roads and the rest (the loss, the
backward pass, the Adam step), its wall time and loss; the first iteration includes warm-up
(and the observation scale), so the summary is the mean of the others. The load average is
printed before and after. CPU time is what the budget counts; on a loaded machine the wall
time is larger.
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np
import torch

from suspensionlab.agents.apg import cars
from suspensionlab.agents.apg.cars import CarAPGConfig, CarAPGTrainer

PARTS = ("passive", "actor", "roads", "rest")


def run(engine: str, config: CarAPGConfig) -> list[dict]:
    """The iterations of one engine: per iteration its parts' CPU-s, wall time and loss."""
    t = CarAPGTrainer(config)
    if engine == "autograd":
        t.twin.run = t.twin.run_autograd
    spent = dict.fromkeys(PARTS[:3], 0.0)

    def timed(part, f):
        def wrapper(*args, **kwargs):
            if part == "objective":
                key = "actor" if torch.is_grad_enabled() else "passive"
            else:
                key = part
            p = time.process_time()
            out = f(*args, **kwargs)
            spent[key] += time.process_time() - p
            return out
        return wrapper

    t.objective_values = timed("objective", t.objective_values)
    t.heights = timed("roads", t.heights)
    roads_of = cars.training_roads
    cars.training_roads = timed("roads", roads_of)
    rows = []
    try:
        for _ in range(config.iterations):
            for k in spent:
                spent[k] = 0.0
            w, p = time.perf_counter(), time.process_time()
            row = t.step()
            total = time.process_time() - p
            rows.append({**spent, "rest": total - sum(spent.values()), "total": total,
                         "wall": time.perf_counter() - w, "loss": row["loss"]})
    finally:
        cars.training_roads = roads_of
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="full", choices=("half", "full"))
    ap.add_argument("--roads", type=int, default=64)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--substeps", type=int, default=1)
    ap.add_argument("--iterations", type=int, default=3)
    ap.add_argument("--engine", default="both", choices=("both", "adjoint", "autograd"))
    a = ap.parse_args()
    config = CarAPGConfig(vehicle=a.vehicle, roads=a.roads, steps=a.steps,
                          substeps=a.substeps, iterations=a.iterations)
    print(f"{a.vehicle} car, {a.roads} roads × {a.steps} steps, {a.substeps} sub-step(s); "
          f"torch {torch.__version__} ({config.torch_threads} thread), numpy "
          f"{np.__version__}, numba {numba.__version__}")
    print(f"load average before: {os.getloadavg()}")
    engines = ("autograd", "adjoint") if a.engine == "both" else (a.engine,)
    means = {}
    for engine in engines:
        rows = run(engine, config)
        for i, r in enumerate(rows, 1):
            parts = ", ".join(f"{k} {r[k]:.2f}" for k in PARTS)
            print(f"{engine} iteration {i}: {r['total']:.2f} CPU-s ({parts}), "
                  f"{r['wall']:.2f} s wall, loss {r['loss']:.10g}")
        steady = rows[1:] or rows
        means[engine] = {k: float(np.mean([r[k] for r in steady])) for k in (*PARTS, "total")}
        m = means[engine]
        print(f"{engine} mean of iterations {2 if len(rows) > 1 else 1}..{len(rows)}: "
              f"{m['total']:.2f} CPU-s (" + ", ".join(f"{k} {m[k]:.2f}" for k in PARTS) + ")")
    if len(means) == 2:
        print(f"speed-up (autograd / adjoint CPU-s): "
              f"{means['autograd']['total'] / means['adjoint']['total']:.1f}×")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
