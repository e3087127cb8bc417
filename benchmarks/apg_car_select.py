"""Car APG recipes scored on a selection road set: the runs of BENCHMARKS.md's car APG search.

    .venv/bin/python benchmarks/apg_car_select.py NAME [FIELD=VALUE ...] [--vehicle half|full]
        [--k 8] [--classics]

Trains `CarAPGTrainer` with `CarAPGConfig`'s defaults changed by FIELD=VALUE (e.g.
``hidden=[64,64]``, ``iterations=240``, ``init_law=lqr``; ``w_seat``, ``w_rotation``,
``w_deflection``, ``w_tyre`` set `comfort.Weights`), then prints one JSON line: the mean over
the standard protocol's 17 scenarios of the % change against passive of the seat's Wk a_w,
the RMS deflection, the RMS tyre load and the vibration total value, on the selection set.
``--classics`` prints the classic laws' lines instead.

The selection set is the standard protocol's scenarios on K roads of validation seeds
(1 500 000 + 1000·class + j, inside the validation range: never an evaluation road, nor a
training road of any trainer), the humps as in the protocol; a recipe chosen on it is then
evaluated on the protocol's own roads and on the held-out sets (`held_out.py`).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from suspensionlab.agents.apg import comfort
from suspensionlab.agents.apg.cars import CarAPGConfig, CarAPGTrainer
from suspensionlab.evaluation import protocols as P
from suspensionlab.evaluation.runner import baseline, evaluate
from suspensionlab.roads.presets import TWO_TRACK_WIDTH
from suspensionlab.roads.seeds import VALIDATION_SEED_BASE
from suspensionlab.roads.two_track import iso8608_two_track
from suspensionlab.vehicle.registry import make_vehicle

SELECTION_BASE = VALIDATION_SEED_BASE + 500_000
TERMS = ("wk_rms_a_seat", "rms_deflection", "rms_tyre_load_ratio", "vibration_total_value")
CLASSICS = ("lqr", "add-stiffness", "add", "skyhook-stiffness", "skyhook", "hybrid", "sh-add",
            "modal-skyhook")


def selection(k: int) -> list:
    """The standard protocol's scenarios on the selection roads (K per ISO cell)."""
    out = []
    for i, cls in enumerate(P.STANDARD_CLASSES):
        seeds = tuple(SELECTION_BASE + 1000 * i + j for j in range(k))
        roads = tuple(iso8608_two_track(cls, P.STANDARD_LENGTH, np.random.default_rng(s),
                                        track=TWO_TRACK_WIDTH, dx=P.STANDARD_DX)
                      for s in seeds)
        out += [P._standard_cell(cls, v, seeds, roads, "selection")
                for v in P.STANDARD_SPEEDS]
    return out + [s for s in P.standard_scenarios(k) if s.road_class is None]


def score(controller, passive, vehicle) -> dict:
    r = evaluate(controller, "standard", passive=passive, vehicle=vehicle)
    return {t: float(np.mean([s.change[t] for s in r.results])) for t in TERMS}


def config(vehicle: str, fields: list[str]) -> CarAPGConfig:
    kw, weights = {}, {}
    for item in fields:
        key, value = item.split("=", 1)
        value = json.loads(value) if value[:1] in "[0123456789-." else value
        if key.startswith("w_"):
            weights[key[2:]] = value
        else:
            kw[key] = tuple(value) if isinstance(value, list) else value
    return CarAPGConfig(vehicle=vehicle, weights=comfort.Weights(**weights), **kw)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("name")
    ap.add_argument("fields", nargs="*")
    ap.add_argument("--vehicle", default="half", choices=("half", "full"))
    ap.add_argument("--k", type=int, default=8)
    ap.add_argument("--classics", action="store_true")
    a = ap.parse_args()
    vehicle = make_vehicle(a.vehicle)
    if a.classics:
        from suspensionlab.controllers.registry import make_controller

        passive = baseline("standard", vehicle=vehicle, scenario_list=selection(a.k))
        for name in CLASSICS:
            print(json.dumps({"name": name, "vehicle": a.vehicle,
                              **score(make_controller(name, vehicle=vehicle), passive,
                                      vehicle)}), flush=True)
        return
    c = config(a.vehicle, a.fields)
    t = CarAPGTrainer(c)
    t.train(progress=False)
    passive = baseline("standard", vehicle=vehicle, scenario_list=selection(a.k))
    print(json.dumps({"name": a.name, "vehicle": a.vehicle, "fields": a.fields,
                      "cpu_s": round(t.cpu_s, 1), **score(t.policy(a.name), passive, vehicle)}))


if __name__ == "__main__":
    main()
