"""CPU-s for APG to reach the authors' published actor on ISO E, from scratch, over seeds.

    .venv/bin/python benchmarks/apg_speed.py --out runs/alg/apg [--seeds 0 1 2 3 4]
        [--preset apg] [--set FIELD=VALUE ...] [--k 50]
    python benchmarks/algorithm_table.py runs/alg/apg runs/alg/ddpg_fast ...   # the row

Each seed trains the preset from scratch (`APGTrainer`, no run folder), one thread. The
clock is the process's CPU time (`time.process_time`) from the trainer's construction (its
validation roads and their passive runs) through every iteration and validation (the
imports a process's first trainer triggers, torch.optim's, are measured once and
reported apart: `first_use_cpu_s`); after
each validation the best validated actor so far is kept with the CPU-s spent until then
(the policy the trainer returns if stopped there), and the CPU-s of the validations alone
are counted too. Outside the timed part, each kept actor is measured on the paper
protocol's ISO E test roads (`evaluate`, K roads, true-time ẍ_b): **the CPU-s to the
authors' actor** is the first kept point at which both ISO E means, Δ mean|ẋ_b| and
Δ mean|ẍ_b| (true time and seed-sampled), are at or below the authors' actor's on the same
roads (measured here when its file is found, `controllers.policy.authors_actor_path`:
−36.12 % and −12.27 % (−11.88 % seed-sampled) on K = 50). As
for the other rows of the algorithm table (`sweep.curve`), the points are also measured
on the first 20 ISO E roads for the velocity thresholds (−36.12 %, −30 %), and the final
actor on the whole paper protocol (test roads) and on the held-out set ``fresh-1``.

Writes OUT/results.json in the sweep's summary format (`sweep.results.summarize`: median
and 95 % bootstrap interval over seeds), which `algorithm_table.py` reads as one row, and
prints a per-seed table.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import torch

from suspensionlab.agents.apg.config import preset
from suspensionlab.agents.apg.trainer import APGTrainer
from suspensionlab.commands.train import parse_set
from suspensionlab.controllers.policy import authors_actor_path, load_authors_actor
from suspensionlab.evaluation.runner import baseline, evaluate
from suspensionlab.sweep.curve import iso_e_baseline, time_to
from suspensionlab.sweep.results import summarize

AUTHORS = {"mean_abs_v_b": -36.12, "mean_abs_a_b": -12.27, "sampled_mean_abs_a_b": -11.88}
"""The authors' published actor on the paper protocol's 50 ISO E test roads [%] (mean
|ẋ_b|, mean |ẍ_b| true time and seed-sampled): used when its file is not found."""
CURVE_K = 20
"""Roads of the velocity-threshold curve, as the algorithm table's sweeps."""
MARKS = (64000, 128000)
"""Env-step marks of the algorithm table's second table (car control steps trained on)."""


class Tracked(APGTrainer):
    """The trainer, keeping its best validated actor after every validation with the CPU-s
    spent so far (its own bookkeeping excluded) and the CPU-s of its validations."""

    def __init__(self, config, start: float) -> None:
        self.start, self.points, self.untimed, self.validation_cpu = start, [], 0.0, 0.0
        super().__init__(config, None, progress=False)

    def validate(self):
        t0 = time.process_time()
        out = super().validate()
        self.validation_cpu += time.process_time() - t0
        return out

    def _validate(self, row):
        super()._validate(row)
        t0 = time.process_time()
        c = self.config
        self.points.append({"iteration": self.iteration,
                            "env_steps": self.iteration * c.roads * c.steps,
                            "cpu_s": t0 - self.start - self.untimed,
                            "validation_cpu_s": self.validation_cpu,
                            "policy": self.best_policy()})
        self.untimed += time.process_time() - t0


def iso_e(policy, k: int, passive) -> dict[str, float]:
    r = evaluate(policy, "paper", k, passive=passive)["iso_E"].change
    return {m: float(r[m]) for m in AUTHORS}


def protocol_metrics(policy, passive, prefix: str = "") -> dict[str, float]:
    res = evaluate(policy, "paper", passive.k, passive=passive)
    return {f"{prefix}{r.scenario.name}.{m}": float(v) for r in res.results
            for m, v in r.change.items() if math.isfinite(v)}


def run_seed(name: str, seed: int, sets: dict, k: int, authors: dict, bases: dict) -> dict:
    torch.set_num_threads(1)
    start = time.process_time()
    trainer = Tracked(preset(name, **{**sets, "seed": seed}), start)
    result = trainer.train()
    cpu = time.process_time() - start - trainer.untimed
    curve = []
    for p in trainer.points:        # outside the timed part
        full, first = iso_e(p["policy"], k, bases["iso_test"]), iso_e(p["policy"], CURVE_K,
                                                                      bases["iso_curve"])
        curve.append({key: p[key] for key in ("iteration", "env_steps", "cpu_s",
                                              "validation_cpu_s")}
                     | {"time_s": round(p["cpu_s"], 3), "velocity_pct": first["mean_abs_v_b"],
                        "acceleration_pct": first["mean_abs_a_b"],
                        "test_velocity_pct": full["mean_abs_v_b"],
                        "test_acceleration_pct": full["mean_abs_a_b"],
                        "test_sampled_pct": full["sampled_mean_abs_a_b"]})
    both = next((c for c in curve if c["test_velocity_pct"] <= authors["mean_abs_v_b"]
                 and c["test_acceleration_pct"] <= authors["mean_abs_a_b"]
                 and c["test_sampled_pct"] <= authors["sampled_mean_abs_a_b"]), None)
    times = time_to(curve, {"beat_authors": AUTHORS["mean_abs_v_b"], "beat_passive_30": -30.0})
    times["beat_authors_both"] = None if both is None else both["time_s"]
    at_steps = {}
    for mark in MARKS:
        i = next((i for i, c in enumerate(curve) if c["env_steps"] >= mark), None)
        if i is not None:
            at_steps[str(mark)] = {"env_steps": curve[i]["env_steps"],
                                   "time_s": curve[i]["time_s"],
                                   "metrics": protocol_metrics(trainer.points[i]["policy"],
                                                               bases["test"])}
    metrics = protocol_metrics(result.policy, bases["test"])
    metrics |= protocol_metrics(result.policy, bases["fresh-1"], "fresh-1:")
    return {"key": f"seed{seed}", "group": name, "params": {"seed": seed, **sets},
            "metrics": metrics, "wall_s": round(result.wall_s, 3), "cpu_s": round(cpu, 3),
            "train_cpu_s": round(cpu - trainer.validation_cpu, 3),
            "validation_cpu_s": round(trainer.validation_cpu, 3),
            "env_steps": result.iterations * trainer.config.roads * trainer.config.steps,
            "iterations": result.iterations, "best_iteration": result.best_iteration,
            "stopped_by": result.stopped_by, "time_to": times, "at_steps": at_steps,
            "both_at": None if both is None else {k2: both[k2] for k2 in (
                "iteration", "cpu_s", "validation_cpu_s", "test_velocity_pct",
                "test_acceleration_pct", "test_sampled_pct")},
            "curve": curve}


def _fmt(v, spec="+.2f") -> str:
    return "never" if v is None else format(v, spec)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="folder for results.json")
    ap.add_argument("--preset", default="apg")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--k", type=int, default=50, help="test and fresh-1 roads per scenario")
    a = ap.parse_args()
    from suspensionlab.agents.apg.config import APGConfig

    sets = parse_set(a.set, APGConfig)
    bases = {"test": baseline("paper", a.k), "fresh-1": baseline("paper", a.k, roads="fresh-1"),
             "iso_test": iso_e_baseline(a.k), "iso_curve": iso_e_baseline(CURVE_K)}
    authors, authors_fresh = dict(AUTHORS), None
    path = authors_actor_path()
    if path.is_file():
        actor = load_authors_actor(path)
        authors = iso_e(actor, a.k, bases["iso_test"])
        fresh = protocol_metrics(actor, bases["fresh-1"])
        authors_fresh = {m: fresh[f"iso_E.{m}"] for m in AUTHORS}
    print(f"the authors' actor on the {a.k} ISO E test roads: {authors} "
          f"({'measured' if path.is_file() else 'BENCHMARKS.md, file not found'}); "
          f"fresh-1: {authors_fresh}", flush=True)
    t0 = time.process_time()                # one-off per process: torch.optim's imports, …
    APGTrainer(preset(a.preset, **sets), None, progress=False)
    first_use = time.process_time() - t0
    t0 = time.process_time()
    APGTrainer(preset(a.preset, **sets), None, progress=False)
    first_use -= time.process_time() - t0
    print(f"the first trainer of a process costs {first_use:.2f} CPU-s more (imports on "
          "first use), not counted below", flush=True)
    load0 = os.getloadavg()
    results = []
    for seed in a.seeds:
        r = run_seed(a.preset, seed, sets, a.k, authors, bases)
        results.append(r)
        m = r["metrics"]
        print(f"seed {seed}: {r['iterations']} iterations, {r['cpu_s']:.1f} CPU-s "
              f"({r['validation_cpu_s']:.1f} of them validating), best {r['best_iteration']}; "
              f"both authors' cells at {_fmt(r['time_to']['beat_authors_both'], '.1f')} CPU-s; "
              f"test {m['iso_E.mean_abs_v_b']:+.2f} / {m['iso_E.mean_abs_a_b']:+.2f} "
              f"({m['iso_E.sampled_mean_abs_a_b']:+.2f}), fresh-1 "
              f"{m['fresh-1:iso_E.mean_abs_v_b']:+.2f} / {m['fresh-1:iso_E.mean_abs_a_b']:+.2f} "
              f"({m['fresh-1:iso_E.sampled_mean_abs_a_b']:+.2f})", flush=True)
    spec = SimpleNamespace(name=a.preset, trainer="apg", preset=a.preset, protocol="paper",
                           k=a.k, select="iso_E.mean_abs_v_b", seed=0)
    summary = summarize(spec, results)
    summary["authors_actor"] = {"test": authors, "fresh-1": authors_fresh}
    summary["first_use_cpu_s"] = round(first_use, 3)
    summary["machine"] = {"platform": platform.platform(), "cpus": os.cpu_count(),
                          "numpy": np.__version__, "torch": torch.__version__,
                          "load_average_start": load0, "load_average_end": os.getloadavg()}
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps({**summary, "trial_results": results},
                                                 indent=2, default=str) + "\n")
    row = summary["rows"][0]
    print(f"\nmedian [95 % bootstrap interval] over seeds {a.seeds}:")
    for key in (f"{road_set}iso_E.{m}" for road_set in ("", "fresh-1:") for m in (
            "mean_abs_v_b", "mean_abs_a_b", "sampled_mean_abs_a_b", "q3_abs_v_b", "q3_abs_a_b",
            "sampled_q3_abs_a_b")):
        s = row["metrics"][key]
        print(f"  {key}: {s['median']:+.2f} [{s['low']:+.2f}, {s['high']:+.2f}]")
    for name, t in row["time_to"].items():
        print(f"  CPU-s to {name}: {t}")
    print(f"  CPU-s (training + validation): {row['cpu_s']}")
    print(f"wrote {out / 'results.json'}")


if __name__ == "__main__":
    main()
