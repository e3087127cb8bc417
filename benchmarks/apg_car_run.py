"""A car APG training run (`agents.apg.cars`) and its policy file, for evaluation with
``suspensionlab evaluate --controller OUT --protocol standard --vehicle half|full``.

The command for a run is ``suspensionlab train --preset apg-half|apg-full`` (a run folder,
checkpoints and ``--resume``, a progress bar, ``--export`` of the policy pair): the presets
are the configs this script's arguments below made the shipped ``pretrained-half`` and
``pretrained-full`` with (tests/test_apg_cars_run.py pins them to the shipped JSON), so
both give the same policy. This script stays for the shipped JSON's ``command`` and for
quick runs without a folder.

    .venv/bin/python benchmarks/apg_car_run.py --out apg_full.safetensors --vehicle full
        [--iterations N] [--roads N] [--steps N] [--substeps N] [--lr X] [--init-gain X]
        [--hidden 64,64] [--init-law lqr] [--w-seat X] [--w-rotation X]
        [--w-deflection X] [--w-tyre X] [--seed 0]

Defaults: `CarAPGConfig`'s and `comfort.Weights`'s (80 iterations of 12 roads × 400 steps
at 2 sub-steps, lr 1e-2, initial gain 0.3, 32 × 32, no cloning: the first runs in
BENCHMARKS.md). ``--init-law lqr`` fits the actor to the car's LQR first
(`CarAPGTrainer.imitate`).

The budget is the iteration count (no wall-clock limit): the same arguments give the same
policy. Prints one line per iteration (loss, gradient norm, cumulative CPU-s, each
objective term over passive on that iteration's roads).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shlex
import sys

from suspensionlab.agents.apg import comfort
from suspensionlab.agents.apg.cars import CarAPGConfig, CarAPGTrainer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--vehicle", default="half", choices=("half", "full"))
    d, w = CarAPGConfig(), comfort.Weights()   # the defaults: the config's, defined once
    ap.add_argument("--iterations", type=int, default=d.iterations)
    ap.add_argument("--roads", type=int, default=d.roads)
    ap.add_argument("--steps", type=int, default=d.steps)
    ap.add_argument("--substeps", type=int, default=d.substeps)
    ap.add_argument("--lr", type=float, default=d.lr)
    ap.add_argument("--init-gain", type=float, default=d.init_gain)
    ap.add_argument("--hidden", default=",".join(map(str, d.hidden)))
    ap.add_argument("--init-law", default=d.init_law)
    for term in ("seat", "rotation", "deflection", "tyre"):
        ap.add_argument(f"--w-{term}", type=float, default=getattr(w, term))
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    weights = comfort.Weights(seat=a.w_seat, rotation=a.w_rotation,
                              deflection=a.w_deflection, tyre=a.w_tyre)
    c = CarAPGConfig(vehicle=a.vehicle, roads=a.roads, steps=a.steps, substeps=a.substeps,
                     iterations=a.iterations, lr=a.lr, init_gain=a.init_gain,
                     hidden=tuple(int(h) for h in a.hidden.split(",")), init_law=a.init_law,
                     weights=weights, seed=a.seed)
    t = CarAPGTrainer(c)
    t.train()
    t.policy(f"apg-{a.vehicle}-seed{a.seed}").save(a.out, {
        "trainer": "suspensionlab.agents.apg.cars", "iteration": str(t.iteration),
        "cpu_s": f"{t.cpu_s:.1f}", "config": json.dumps(dataclasses.asdict(c)),
        "command": shlex.join(["benchmarks/apg_car_run.py", *sys.argv[1:]])})
    print(f"{t.iteration} iterations, {t.cpu_s:.1f} CPU-s; policy written to {a.out}")


if __name__ == "__main__":
    main()
