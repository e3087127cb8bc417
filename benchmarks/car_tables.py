"""The half- and full-car standard-protocol tables of docs/results/cars.md and BENCHMARKS from a
``compare --json`` file, and the shipping rule of a learned car policy (issue 10 item 8).

    .venv/bin/python benchmarks/car_tables.py results/compare_half.json

Columns: the % change against passive of the seat's Wk a_w (``wk_rms_a_seat``), the
point vibration total value (``vibration_total_value``: seat Wk with We pitch and roll),
the RMS deflection over all corners and the RMS tyre load ratio, each the mean over the
protocol's 17 scenarios, then the seat a_w change on ISO D at 20 m/s and the hump at 5 m/s.
The rule: a policy beats the classic laws if its mean seat a_w change is below the best
classic law's (lowest mean seat a_w change) at no more mean RMS deflection change.
"""

from __future__ import annotations

import json
import sys

COLUMNS = (("wk_rms_a_seat", "seat a_w"), ("vibration_total_value", "VTV"),
           ("rms_deflection", "RMS defl"), ("rms_tyre_load_ratio", "RMS tyre"))
SINGLE = (("iso_D@20", "wk_rms_a_seat", "seat a_w ISO D 20"),
          ("hump@5", "wk_rms_a_seat", "seat a_w hump 5"))


def summary(doc: dict) -> dict[str, dict[str, float]]:
    """Controller → {metric: mean % change over the scenarios, and the single cells}."""
    scenarios = doc["scenarios"]
    out: dict[str, dict[str, float]] = {}
    for c in doc["controllers"]:
        name = c["name"]
        row = {}
        for key, _ in COLUMNS:
            vals = [sc["rows"][name]["change_pct"][key] for sc in scenarios.values()]
            row[key] = sum(vals) / len(vals)
        for sc, key, label in SINGLE:
            if sc in scenarios:
                row[label] = scenarios[sc]["rows"][name]["change_pct"][key]
        row["kind"] = c["kind"]
        out[name] = row
    return out


def table(doc: dict) -> str:
    rows = summary(doc)
    heads = [label for _, label in COLUMNS] + [label for *_, label in SINGLE]
    keys = [k for k, _ in COLUMNS] + [label for *_, label in SINGLE]
    lines = ["| controller | " + " | ".join(f"{h} [%]" for h in heads) + " |",
             "|---|" + "---:|" * len(heads)]
    for name, row in rows.items():
        lines.append(f"| {name} | " + " | ".join(f"{row[k]:+.2f}" for k in keys) + " |")
    return "\n".join(lines)


def verdict(doc: dict) -> str:
    rows = summary(doc)
    classic = {n: r for n, r in rows.items() if r["kind"] == "classic"}
    best = min(classic, key=lambda n: classic[n]["wk_rms_a_seat"])
    b = classic[best]
    lines = [f"best classic law on mean seat a_w: {best} ({b['wk_rms_a_seat']:+.2f} % seat a_w,"
             f" {b['rms_deflection']:+.2f} % RMS deflection)"]
    for name, r in rows.items():
        if r["kind"] == "policy":
            ok = (r["wk_rms_a_seat"] < b["wk_rms_a_seat"]
                  and r["rms_deflection"] <= b["rms_deflection"])
            lines.append(f"{name}: {r['wk_rms_a_seat']:+.2f} % seat a_w, "
                         f"{r['rms_deflection']:+.2f} % RMS deflection: "
                         f"{'beats it (ship)' if ok else 'does not beat it (do not ship)'}")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    for path in argv:
        with open(path) as f:
            doc = json.load(f)
        print(f"{path}: {doc['vehicle']} car, protocol {doc['protocol']}, K = {doc['k']}\n")
        print(table(doc))
        print()
        print(verdict(doc))
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
