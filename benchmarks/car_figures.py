"""The half- and full-car figures of docs/guide/physics.md: passive against per-corner
skyhook-stiffness on ISO D at 20 m/s (the full car on a two-track road), 5 s.

    .venv/bin/python benchmarks/car_figures.py [OUT_DIR]        # default docs/figures

Writes half_car.png and full_car.png (`evaluation.plots.car_panels`: road, heave, pitch,
roll and every corner's deflection, in the signs of ISO 8855).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from suspensionlab.controllers import make_controller
from suspensionlab.evaluation.plots import car_panels
from suspensionlab.roads import road_from_spec
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle.registry import make_vehicle

CASES = (("half", "iso:D"), ("full", "iso2:D"))
"""(vehicle, road spec): the single-track road reaches the rear axle L/v later; the
two-track road gives the full car's left and right wheels their own profiles."""


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, spec in CASES:
        vehicle = make_vehicle(name)
        road = road_from_spec(spec, np.random.default_rng(0), length=120.0)
        records = [simulate(vehicle, road, make_controller(law, vehicle=vehicle), steps=500,
                            speed=20.0, substeps=10) for law in ("passive", "skyhook-stiffness")]
        path = car_panels(records, ["passive", "skyhook-stiffness"], out / f"{name}_car.png",
                          vehicle, title=f"{name} car (CommonRoad vehicle 1), ISO D at 20 m/s: "
                          "passive vs per-corner skyhook-stiffness")
        print(f"wrote {path}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/figures"))
