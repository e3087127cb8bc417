"""The algorithm table: several sweeps (one algorithm each, seeds only) side by side.

    suspensionlab sweep examples/algorithms/ddpg_fast.toml --out sweeps/alg/ddpg_fast   # etc.
    python benchmarks/apg_speed.py --out sweeps/alg/apg          # APG (no sweep trainer)
    python benchmarks/algorithm_table.py sweeps/alg/apg sweeps/alg/ddpg_fast sweeps/alg/sb3_td3 ...
    python benchmarks/algorithm_table.py ... sweeps/alg/sb3_ddpg+sweeps/alg/sb3_ddpg_b

Reads each sweep's ``results.json`` (`sweep.results`: median and 95 % bootstrap interval
over seeds) and prints two Markdown tables: at the common time budget (the env steps each
reached, the ISO E changes of mean |ẋ_b| and true-time mean |ẍ_b| on the protocol's K
roads, the hump scenarios' velocity change, and the training time to each threshold of
the curve), and at the largest env-step mark every sweep's seeds reached (the same
changes of the policy each trainer had at that many env steps).

APG's row comes from `apg_speed.py`, which writes the same summary: its CPU-s count
everything from the trainer's construction (validation included), its curve has a point
after every validation (every `validate_every` iterations) instead of every 10 CPU-s, its
env steps are the car control steps it trained on (iterations × roads × steps), and its
``beat_authors_both`` column is the CPU-s to both ISO E means of the authors' actor on the K
test roads (the others' ``beat_authors``: velocity on the first 20).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from suspensionlab.sweep.results import format_time

LABELS = {"ddpg_fast": "our DDPG, fast preset", "sb3_td3": "SB3 TD3",
          "sb3_sac": "SB3 SAC (zoo defaults)", "sb3_ppo": "SB3 PPO (zoo defaults)",
          "sb3_ddpg": "SB3 DDPG", "apg": "our APG, apg preset (causal)",
          "apg-preview": "our APG, apg-preview preset (1 s preview)"}
"""Row label of each sweep of examples/algorithms/ (a sweep named otherwise: its name; a
searched setting's file names its setting in its sweep name)."""


def _cell(stat: dict | None, fmt: str = "{:+.2f}") -> str:
    if stat is None:
        return "—"
    return (f"{fmt.format(stat['median'])} [{fmt.format(stat['low'])}, "
            f"{fmt.format(stat['high'])}]")


def _merged(folders: list[str]) -> dict:
    """The summary of the trials of several folders of one sweep file that split its seeds
    (``A+B``: e.g. seeds 0-2 in A, 3-4 in B, run side by side), as `sweep.results` makes it."""
    from suspensionlab.sweep.results import summarize
    from suspensionlab.sweep.spec import SweepSpec

    spec = SweepSpec.from_json((Path(folders[0]) / "sweep.json").read_text())
    results = []
    for f, folder in enumerate(folders):
        for path in sorted(Path(folder).glob("trials/*/result.json")):
            r = json.loads(path.read_text())
            results.append({**r, "key": f"{f}:{r['key']}"})
    seeds = [r["params"].get("seed") for r in results]
    if len(set(seeds)) != len(seeds):
        raise SystemExit(f"{'+'.join(folders)}: a seed appears twice ({sorted(seeds)})")
    return summarize(spec, results)


def load(folder: str | Path) -> dict:
    """The one configuration row of a seeds-only sweep, with its sweep's name and trainer
    (``A+B``: the trials of folders A and B together, `_merged`)."""
    parts = str(folder).split("+")
    data = (_merged(parts) if len(parts) > 1
            else json.loads((Path(folder) / "results.json").read_text()))
    if len(data["rows"]) != 1:
        raise SystemExit(f"{folder}: {len(data['rows'])} configurations; one expected")
    return {"name": LABELS.get(data["name"], data["name"]), "trainer": data["trainer"],
            "k": data["k"],
            **data["rows"][0]}


def tables(rows: list[dict], mark: str | None = None) -> str:
    """The two Markdown tables (see the module docstring)."""
    thresholds = sorted({n for r in rows for n in r.get("time_to", {})})
    head = ["algorithm", "seeds", "env steps reached", "CPU-s", "Δ mean\\|ẋ_b\\| ISO E %",
            "Δ mean\\|ẍ_b\\| ISO E %", "Δ mean\\|ẋ_b\\| hump %", "Δ mean\\|ẋ_b\\| multihump %"]
    head += [f"CPU-s to {n}" for n in thresholds]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        m = r["metrics"]
        cells = [r["name"], str(len(r["seeds"])), _cell(r.get("env_steps"), "{:.0f}"),
                 _cell(r.get("cpu_s"), "{:.0f}"), _cell(m.get("iso_E.mean_abs_v_b")),
                 _cell(m.get("iso_E.mean_abs_a_b")), _cell(m.get("hump.mean_abs_v_b")),
                 _cell(m.get("multihump.mean_abs_v_b"))]
        cells += [format_time(r.get("time_to", {}).get(n)) for n in thresholds]
        out.append("| " + " | ".join(cells) + " |")
    common = set.intersection(*(set(r.get("at_steps", {})) for r in rows)) if rows else set()
    mark = mark or (max(common, key=int) if common else None)
    if mark is None:
        return "\n".join(out)
    out += ["", f"At {int(mark):,} env steps (the first curve point at or past it):", "",
            "| algorithm | env steps | CPU-s then | Δ mean\\|ẋ_b\\| ISO E % | "
            "Δ mean\\|ẍ_b\\| ISO E % |", "|---|---|---|---|---|"]
    for r in rows:
        a = r["at_steps"].get(mark)
        if a is None:
            out.append(f"| {r['name']} | not reached by every seed | | | |")
            continue
        out.append(f"| {r['name']} | {_cell(a['env_steps'], '{:.0f}')} | "
                   f"{_cell(a['time_s'], '{:.0f}')} | "
                   f"{_cell(a['metrics'].get('iso_E.mean_abs_v_b'))} | "
                   f"{_cell(a['metrics'].get('iso_E.mean_abs_a_b'))} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweeps", nargs="+", help="sweep folders (each with results.json); "
                                              "A+B: two folders that split one sweep's seeds")
    ap.add_argument("--mark", default=None, help="env-step mark of the second table "
                                                 "(default: the largest all reached)")
    args = ap.parse_args(argv)
    rows = [load(f) for f in args.sweeps]
    print(tables(rows, args.mark))
    print(f"\nmedian [95 % bootstrap interval of the median] over seeds; % change vs passive "
          f"on the paper protocol (K = {rows[0]['k']}); never = not within the budget",
          file=sys.stdout)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
