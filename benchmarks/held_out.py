"""A controller's standard-protocol figures on several road sets, each with a bootstrap
interval: the claim checked on roads that training and selection never saw.

    .venv/bin/python benchmarks/held_out.py --controller pretrained-full --vehicle full
        [--road-sets test,fresh-1,fresh-2] [--k 20] [--boot 2000] [--json OUT]

Per road set: the mean over the protocol's 17 scenarios of the % change against passive
(same roads) of the seat's Wk a_w and the RMS deflection, as `evaluate` reports them, and
a 95 % percentile interval from resampling each scenario's K roads with replacement
(paired: the controller and passive on the same drawn roads; the pooled RMS of a draw is
the root mean of its roads' mean squares, equal-length runs). The humps are one road
repeated K times, so they add no spread.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from suspensionlab.controllers.registry import make_controller
from suspensionlab.evaluation.metrics import metrics
from suspensionlab.evaluation.protocols import _rows
from suspensionlab.evaluation.runner import evaluate
from suspensionlab.vehicle.registry import make_vehicle

TERMS = ("wk_rms_a_seat", "rms_deflection")


def per_road(rec, vehicle, k: int) -> np.ndarray:
    """(k, len(TERMS)): each road's own value of each term."""
    return np.array([[metrics(_rows(rec, i, i + 1), vehicle)[t] for t in TERMS]
                     for i in range(k)])


def road_set(controller, vehicle, name: str, k: int, boot: int, seed: int = 0) -> dict:
    r = evaluate(controller, "standard", k, vehicle=vehicle, roads=name)
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, k, size=(boot, k))
    mean = {t: float(np.mean([s.change[t] for s in r.results])) for t in TERMS}
    boots = np.zeros((boot, len(TERMS)))
    for s in r.results:
        c, p = per_road(s.record, vehicle, k), per_road(s.passive_record, vehicle, k)
        pooled = np.sqrt((c ** 2).mean(0)) / np.sqrt((p ** 2).mean(0)) * 100 - 100
        want = np.array([s.change[t] for t in TERMS])
        assert np.allclose(pooled, want, atol=1e-6), (s.scenario.name, pooled, want)
        cb = np.sqrt((c[draws] ** 2).mean(1))               # (boot, terms)
        pb = np.sqrt((p[draws] ** 2).mean(1))
        boots += (cb / pb * 100 - 100) / len(r.results)
    lo, hi = np.percentile(boots, [2.5, 97.5], axis=0)
    return {"road_set": name, "k": k, "scenarios": len(r.results),
            **{t: {"mean_change_pct": mean[t], "ci95": [float(lo[j]), float(hi[j])]}
               for j, t in enumerate(TERMS)}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", required=True)
    ap.add_argument("--vehicle", default="full")
    ap.add_argument("--road-sets", default="test,fresh-1,fresh-2")
    ap.add_argument("--k", type=int, default=20)
    ap.add_argument("--boot", type=int, default=2000)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    vehicle = make_vehicle(a.vehicle)
    ctrl = make_controller(a.controller, vehicle=vehicle)
    out = []
    for name in a.road_sets.split(","):
        row = road_set(ctrl, vehicle, name.strip(), a.k, a.boot)
        out.append(row)
        print(f"{a.controller} on {row['road_set']}: " + "; ".join(
            f"{t} {row[t]['mean_change_pct']:+.2f} % [{row[t]['ci95'][0]:+.2f}, "
            f"{row[t]['ci95'][1]:+.2f}]" for t in TERMS), flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"controller": a.controller, "vehicle": a.vehicle, "sets": out}, f,
                      indent=2)
        print(f"wrote {a.json}")


if __name__ == "__main__":
    main()
