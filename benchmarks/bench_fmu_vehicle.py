"""Per-step cost of a plant FMU in the closed loop against the native model, in one run.

    .venv/bin/python benchmarks/bench_fmu_vehicle.py [--cars 10] [--steps 1000] [--repeats 3]

Exports each vehicle's plant FMU (`export --format fmu --vehicle ...`), then times
`simulate` of the same controller on the same class-E roads with the native model and
with the FMU through `FmuVehicle` (FMPy, one FMU instance per car), taking turns, best of
``--repeats`` each after a warm-up run (numba compiled, FMU loaded). Prints the seconds
per control step of the batch, their ratio, and the largest relative difference of the
two records (0.0 expected: the round trip of tests/test_fmu_vehicle.py).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from suspensionlab.controllers.registry import make_controller
from suspensionlab.export.fmu_plant import export_plant_fmu
from suspensionlab.roads.paper import paper_iso_road
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle.fmu_vehicle import FmuVehicle
from suspensionlab.vehicle.registry import VEHICLES

LAWS = {"quarter": "pretrained", "half": "skyhook", "full": "skyhook"}
"""The controller driving each vehicle."""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cars", type=int, default=10)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    roads = [paper_iso_road("E", np.random.default_rng(i)) for i in range(args.cars)]
    print(f"{args.cars} cars × {args.steps} steps, true-time outputs on; best of "
          f"{args.repeats}")
    print(f"{'vehicle':<8} {'native s/step':>14} {'FMU s/step':>12} {'ratio':>7} "
          f"{'max rel diff':>13}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, law in LAWS.items():
            native = VEHICLES[name]()
            fmu_path = export_plant_fmu(native, Path(tmp) / f"{name}.fmu")
            (Path(tmp) / f"{name}.toml").write_text(
                f'fmu = "{fmu_path.name}"\nvehicle = "{name}"\n')
            fmu = FmuVehicle(Path(tmp) / f"{name}.toml")
            best = {"native": np.inf, "fmu": np.inf}
            recs = {}
            for rep in range(args.repeats + 1):
                for key, model in (("native", native), ("fmu", fmu)):
                    t0 = time.perf_counter()
                    recs[key] = simulate(model, roads, make_controller(law, vehicle=model),
                                         steps=args.steps)
                    if rep:                               # the first run is the warm-up
                        best[key] = min(best[key], time.perf_counter() - t0)
            a, b = recs["native"].signals, recs["fmu"].signals
            diff = max(float(np.abs(a[k] - b[k]).max() / max(1.0, np.abs(a[k]).max()))
                       for k in a)
            n, f = best["native"] / args.steps, best["fmu"] / args.steps
            print(f"{name:<8} {n:>14.3g} {f:>12.3g} {f / n:>7.1f} {diff:>13.3g}")


if __name__ == "__main__":
    main()
