"""CPU-s of one car APG iteration (`agents.apg.cars`): the passive pass, the actor's pass and
the backward pass through the differentiable closed loop (issue 24's figure: the full car,
64 roads × 10 s).

    .venv/bin/python benchmarks/bench_apg_car.py [--vehicle full] [--roads 64] [--steps 1000]
        [--substeps 1] [--iterations 3]

Prints each iteration's process CPU time and wall time (the first includes torch's warm-up)
and the load average before and after. CPU time is what the budget counts; on a loaded
machine the wall time is larger.
"""

from __future__ import annotations

import argparse
import os
import time

from suspensionlab.agents.apg.cars import CarAPGConfig, CarAPGTrainer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="full", choices=("half", "full"))
    ap.add_argument("--roads", type=int, default=64)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--substeps", type=int, default=1)
    ap.add_argument("--iterations", type=int, default=3)
    a = ap.parse_args()
    print(f"load average before: {os.getloadavg()}")
    t = CarAPGTrainer(CarAPGConfig(vehicle=a.vehicle, roads=a.roads, steps=a.steps,
                                   substeps=a.substeps, iterations=a.iterations))
    for _ in range(a.iterations):
        w, p = time.perf_counter(), time.process_time()
        t.step()
        print(f"iteration {t.iteration}: {time.process_time() - p:.2f} CPU-s, "
              f"{time.perf_counter() - w:.2f} s wall")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
