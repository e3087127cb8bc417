"""CPU-s of one quarter-car APG iteration (`APGTrainer.step`) and one validation.

    .venv/bin/python benchmarks/bench_apg_iteration.py [--steps 7]
    # the same on an older tree, for a before/after ratio measured side by side:
    git archive REV src | tar -x -C /tmp/old
    PYTHONPATH=/tmp/old/src .venv/bin/python benchmarks/bench_apg_iteration.py

Two configurations, both written as overrides of ``apg-preview`` (so an older tree without
the ``apg`` preset runs them too): the causal actor of ``apg`` (state, 32-32, 16 roads of
300 steps) and ``apg-preview`` itself (1 s preview, 64-64, 32 roads of 1000 steps). Each
time is the median of `--steps` iterations after one untimed one (one torch thread, one
BLAS thread, as the trainer runs) and of three validations (50 roads and the two humps);
``construct`` is a second trainer's construction in the process (the first pays
torch.optim's imports). Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import time

import torch

from suspensionlab.agents.apg.config import preset
from suspensionlab.agents.apg.trainer import APGTrainer
from suspensionlab.common.blas import one_blas_thread

CONFIGS = {"causal 16x300 32-32": dict(observation="state", hidden=(32, 32), roads=16,
                                       steps=300, validation_roads=50),
           "apg-preview 32x1000 64-64": {}}


def median(xs: list[float]) -> float:
    return sorted(xs)[len(xs) // 2]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=7, help="timed iterations per configuration")
    a = ap.parse_args()
    torch.set_num_threads(1)
    torch.optim.Adam([torch.zeros(1, requires_grad=True)])      # torch.optim's imports
    out = {}
    for name, kw in CONFIGS.items():
        t0 = time.process_time()
        trainer = APGTrainer(preset("apg-preview", **kw), None, progress=False)
        out[f"{name} construct"] = round(time.process_time() - t0, 4)
        with one_blas_thread():
            trainer.step()
            steps, vals = [], []
            for _ in range(a.steps):
                t0 = time.process_time()
                trainer.step()
                steps.append(time.process_time() - t0)
            for _ in range(3):
                t0 = time.process_time()
                trainer.validate()
                vals.append(time.process_time() - t0)
        out[f"{name} step"] = round(median(steps), 4)
        out[f"{name} validate"] = round(median(vals), 4)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
