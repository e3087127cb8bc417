"""Nominal against robust training: DDPG `fast` and `fast-robust` seeds on the robustness grid.

    .venv/bin/python benchmarks/robust_training.py --runs runs/fast_s* runs/robust_s* \
        --out runs/robust_training.json

Each run folder's ``best_policy.safetensors`` (and the reference controllers, default
passive, skyhook-stiffness, lqr, pretrained) is driven over the robustness protocol
(`evaluation.robustness`, K roads per scenario, passive shared). Per controller and
scenario it prints the % change vs passive of mean |ẋ_b| and true-time mean |ẍ_b|,
nominal and worst over the one-factor grid (and which condition), then per preset the
mean and standard deviation over its seeds. Results are kept in ``--out`` (a controller
already there is not run again), so the script can be run as seeds finish.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from suspensionlab.controllers.registry import make_controller  # noqa: E402
from suspensionlab.evaluation.report import write_json  # noqa: E402
from suspensionlab.evaluation.robustness import Cache, evaluate_robustness  # noqa: E402
from suspensionlab.evaluation.robustness_report import (  # noqa: E402
    format_robustness_comparison,
    robustness_json,
)

METRICS = ("mean_abs_v_b", "mean_abs_a_b")


def _sd(x: list[float]) -> float:
    return statistics.stdev(x) if len(x) > 1 else 0.0


def summary(doc: dict) -> dict:
    """{scenario: {metric: (nominal %, worst %, worst condition)}} of a robustness doc."""
    return {sc: {m: (v["worst"][m]["nominal_change_pct"], v["worst"][m]["change_pct"],
                     v["worst"][m]["condition"]) for m in METRICS}
            for sc, v in doc["scenarios"].items()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", nargs="*", default=[], help="run folders (best_policy.safetensors)")
    p.add_argument("--controllers", default="passive,skyhook-stiffness,lqr,pretrained")
    p.add_argument("--k", type=int, default=10)
    p.add_argument("--out", default="runs/robust_training.json")
    args = p.parse_args()
    out = Path(args.out)
    done = json.loads(out.read_text()) if out.is_file() else {}
    specs = [(n, n) for n in args.controllers.split(",") if n]
    specs += [(Path(r).name, str(Path(r) / "best_policy.safetensors")) for r in args.runs
              if (Path(r) / "summary.json").is_file()]
    cache = Cache()
    results = []
    for label, spec in specs:
        if label in done and done[label]["k"] == args.k:
            continue
        ctrl = make_controller(spec)
        ctrl.name = label
        r = evaluate_robustness(ctrl, args.k, cache=cache)
        results.append(r)
        done[label] = robustness_json(r, policy=spec)
        write_json(done, out)
        print(f"{label}: done", file=sys.stderr)
    if results:
        print(format_robustness_comparison(results))
    print(f"\nK = {args.k}, load average {os.getloadavg()}")
    rows = {label: summary(doc) for label, doc in done.items()}
    scs = list(next(iter(rows.values())))
    print("\nper controller: nominal % → worst % [condition]")
    for label, s in rows.items():
        cells = [f"{sc} {m}: {a:+.1f} → {b:+.1f} [{c}]" for sc in scs for m in METRICS
                 for a, b, c in [s[sc][m]]]
        print(f"{label:<22}" + "; ".join(cells))
    print("\nper preset, mean ± std over seeds: nominal % / worst %")
    for group in ("fast_s", "robust_s"):
        members = [s for label, s in rows.items() if label.startswith(group)]
        if not members:
            continue
        cells = []
        for sc in scs:
            for m in METRICS:
                nom = [s[sc][m][0] for s in members]
                wor = [s[sc][m][1] for s in members]
                cells.append(f"{sc} {m}: {statistics.mean(nom):+.1f} ± {_sd(nom):.1f} / "
                             f"{statistics.mean(wor):+.1f} ± {_sd(wor):.1f}")
        print(f"{group}* ({len(members)} seeds): " + "; ".join(cells))


if __name__ == "__main__":
    main()
