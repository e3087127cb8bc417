"""Per-seed rows, the median and the range of a learned car controller on the standard
protocol, from one ``evaluate --json`` file per seed (the docs' car tables).

    .venv/bin/python benchmarks/car_seeds.py NAME eval_s0.json eval_s1.json ...

Columns as `car_tables.py`: the % change against passive of the seat's Wk a_w, the
vibration total value, the RMS deflection over all corners and the RMS tyre load ratio,
each the mean over the protocol's 17 scenarios, then the seat a_w change on ISO D at
20 m/s and on the hump at 5 m/s.
"""

from __future__ import annotations

import json
import statistics
import sys

from car_tables import COLUMNS, SINGLE


def row(doc: dict) -> dict[str, float]:
    """{column: value} of one `evaluate --json` document."""
    scenarios = doc["scenarios"]
    out = {}
    for key, _ in COLUMNS:
        vals = [sc["metrics"][key]["change_pct"] for sc in scenarios.values()]
        out[key] = sum(vals) / len(vals)
    for sc, key, label in SINGLE:
        out[label] = scenarios[sc]["metrics"][key]["change_pct"]
    return out


def table(name: str, paths: list[str]) -> str:
    keys = [k for k, _ in COLUMNS] + [label for *_, label in SINGLE]
    heads = [label for _, label in COLUMNS] + [label for *_, label in SINGLE]
    rows = [row(json.load(open(p))) for p in paths]
    lines = ["| " + name + " | " + " | ".join(f"{h} [%]" for h in heads) + " |",
             "|---|" + "---:|" * len(heads)]
    for path, r in zip(paths, rows, strict=True):
        lines.append(f"| {path} | " + " | ".join(f"{r[k]:+.2f}" for k in keys) + " |")
    med = {k: statistics.median(r[k] for r in rows) for k in keys}
    lo = {k: min(r[k] for r in rows) for k in keys}
    hi = {k: max(r[k] for r in rows) for k in keys}
    lines.append(f"| median of {len(rows)} | " + " | ".join(f"{med[k]:+.2f}" for k in keys)
                 + " |")
    lines.append("| range | " + " | ".join(f"{lo[k]:+.2f} … {hi[k]:+.2f}" for k in keys)
                 + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(table(sys.argv[1], sys.argv[2:]))
