"""A sweep's results: per configuration, median and 95 % bootstrap interval over seeds.

Trials of one configuration (`spec.trials` ``group``) differ only in their seed. For
each metric (% change vs passive per scenario, `evaluation.metrics`) and the training
wall-clock, the median over the group's seeds and a 95 % percentile-bootstrap interval
of that median (`BOOTSTRAP` resamples of the seeds, from ``default_rng(spec.seed)``); a
group of one seed has the interval [value, value]. The best configuration has the
lowest median of the selection metric (a reduction is negative).

Trials with a learning curve (`curve`) add per configuration: ``time_to`` (median and
interval of the wall-clock to each threshold; a seed that never reached it counts as
later than every seed that did, and the median is None = never when half or more never
did), ``env_steps`` and ``cpu_s`` (reached within the budget), and ``at_steps`` (the
protocol metrics at each env-step mark that all its seeds reached).
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from .spec import SweepSpec

BOOTSTRAP = 2000
"""Bootstrap resamples per interval."""
LEVEL = 0.95
"""Confidence level of the intervals."""


def median_interval(values: list[float], rng: np.random.Generator
                    ) -> tuple[float, float, float]:
    """(median, low, high): the median of `values` and its 95 % bootstrap interval."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if x.size == 0:
        return math.nan, math.nan, math.nan
    med = float(np.median(x))
    if x.size == 1:
        return med, med, med
    boot = np.median(x[rng.integers(0, x.size, (BOOTSTRAP, x.size))], axis=1)
    lo, hi = np.quantile(boot, [(1 - LEVEL) / 2, (1 + LEVEL) / 2])
    return med, float(lo), float(hi)


NEVER = 1e12
"""Stand-in for "never reached" in the time-to-threshold statistics [s]."""


def _stat(values: list[float], rng: np.random.Generator) -> dict[str, float]:
    med, lo, hi = median_interval(values, rng)
    return {"median": med, "low": lo, "high": hi}


def _time_stat(values: list[float | None], rng: np.random.Generator) -> dict[str, Any]:
    """Median and interval of times where None means never (None in the result too)."""
    med, lo, hi = median_interval([NEVER if v is None else v for v in values], rng)
    def back(v):            # an even count's median may average a time with NEVER: never
        return None if v >= NEVER / 4 else v
    return {"median": back(med), "low": back(lo), "high": back(hi),
            "reached": sum(v is not None for v in values), "of": len(values)}


def _tracked(members: list[dict[str, Any]], rng: np.random.Generator
             ) -> dict[str, Any]:
    """The curve statistics of one configuration (empty without curves)."""
    out: dict[str, Any] = {}
    if all("cpu_s" in r for r in members):
        out["cpu_s"] = _stat([r["cpu_s"] for r in members], rng)
    if all("env_steps" in r for r in members):
        out["env_steps"] = _stat([r["env_steps"] for r in members], rng)
    if not all("time_to" in r for r in members):
        return out
    names = sorted({n for r in members for n in r["time_to"]})
    out["time_to"] = {n: _time_stat([r["time_to"].get(n) for r in members], rng)
                      for n in names}
    marks = set.intersection(*(set(r["at_steps"]) for r in members))
    out["at_steps"] = {}
    for mark in sorted(marks, key=int):
        rows = [r["at_steps"][mark] for r in members]
        metrics = sorted({m for a in rows for m in a["metrics"]})
        out["at_steps"][mark] = {
            "env_steps": _stat([a["env_steps"] for a in rows], rng),
            "time_s": _stat([a["time_s"] for a in rows], rng),
            "metrics": {m: _stat([a["metrics"].get(m) for a in rows], rng) for m in metrics}}
    return out


def selection_metric(spec: SweepSpec, results: list[dict[str, Any]]) -> str:
    """The metric that picks the best configuration: the spec's, else ISO E mean |ẋ_b| (the
    paper protocol), else the first scenario's mean |ẋ_b|."""
    if spec.select:
        return spec.select
    names = sorted(results[0]["metrics"]) if results else []
    if "iso_E.mean_abs_v_b" in names:              # the paper protocol's headline cell
        return "iso_E.mean_abs_v_b"
    return next((n for n in names if n.endswith(".mean_abs_v_b")), names[0] if names else "")


def summarize(spec: SweepSpec, results: list[dict[str, Any]]) -> dict[str, Any]:
    """The sweep's summary: one row per configuration, and the best one."""
    rng = np.random.default_rng(spec.seed)
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in sorted(results, key=lambda r: r["key"]):
        groups.setdefault(r["group"], []).append(r)
    select = selection_metric(spec, results)
    rows = []
    for label, members in groups.items():
        metrics = sorted({m for r in members for m in r["metrics"]})
        stats = {m: median_interval([r["metrics"].get(m) for r in members], rng)
                 for m in metrics}
        wall = median_interval([r["wall_s"] for r in members], rng)
        params = {k: v for k, v in members[0]["params"].items() if k != "seed"}
        rows.append({"group": label, "params": params,
                     "seeds": [r["params"].get("seed") for r in members],
                     "trials": [r["key"] for r in members],
                     "select_values": [r["metrics"].get(select) for r in members],
                     "metrics": {m: {"median": s[0], "low": s[1], "high": s[2]}
                                 for m, s in stats.items()},
                     "wall_s": {"median": wall[0], "low": wall[1], "high": wall[2]},
                     **_tracked(members, rng)})
    ranked = [r for r in rows if select in r["metrics"]
              and math.isfinite(r["metrics"][select]["median"])]
    best = min(ranked, key=lambda r: r["metrics"][select]["median"]) if ranked else None
    best_trial = None
    if best is not None:
        members = [r for r in results if r["group"] == best["group"]]
        best_trial = min(members, key=lambda r: r["metrics"].get(select, math.inf))["key"]
    return {"name": spec.name, "trainer": spec.trainer, "preset": spec.preset,
            "protocol": spec.protocol, "k": spec.k, "select": select,
            "interval": f"{LEVEL:.0%} percentile bootstrap of the median over seeds "
                        f"({BOOTSTRAP} resamples)",
            "rows": rows, "best": None if best is None else best["group"],
            "best_trial": best_trial, "trials": len(results)}


def headline(summary: dict[str, Any]) -> list[str]:
    """Metrics shown in the table: mean |ẋ_b| and mean |ẍ_b| of every scenario, and the
    selection metric."""
    names = sorted({m for r in summary["rows"] for m in r["metrics"]})
    shown = [m for m in names if m.endswith((".mean_abs_v_b", ".mean_abs_a_b"))]
    if summary["select"] and summary["select"] not in shown:
        shown.insert(0, summary["select"])
    return shown


def table(summary: dict[str, Any]) -> str:
    """The results as text: rows configurations, columns median [low, high] per metric."""
    cols = headline(summary)
    head = ["configuration", "seeds"] + cols + ["wall-clock [s]"]
    lines = []
    for r in summary["rows"]:
        cells = [r["group"] + (" *" if r["group"] == summary["best"] else ""),
                 str(len(r["seeds"]))]
        for m in cols:
            s = r["metrics"].get(m)
            cells.append("—" if s is None else
                         f"{s['median']:+.2f} [{s['low']:+.2f}, {s['high']:+.2f}]")
        w = r["wall_s"]
        cells.append(f"{w['median']:.1f} [{w['low']:.1f}, {w['high']:.1f}]")
        lines.append(cells)
    names = sorted({n for r in summary["rows"] for n in r.get("time_to", {})})
    if names:
        head += ["env steps"] + [f"time to {n} [s]" for n in names]
        for r, cells in zip(summary["rows"], lines, strict=True):
            cells.append(f"{r['env_steps']['median']:.0f}" if "env_steps" in r else "—")
            for n in names:
                cells.append(format_time(r.get("time_to", {}).get(n)))
    widths = [max([len(h), *(len(c[i]) for c in lines)]) for i, h in enumerate(head)]
    out = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
    out += ["  ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) for cells in lines]
    if not lines:
        out.append("(no trial finished)")
    out.append(f"% change vs passive, median [95 % bootstrap interval] over seeds; * best by "
               f"{summary['select'] or 'the selection metric'} (lower is better)")
    return "\n".join(out)


def format_time(t: dict[str, Any] | None) -> str:
    """A time-to-threshold statistic as text: median [low, high] (reached/of); never = ∞."""
    if t is None:
        return "—"
    def f(v):
        return "never" if v is None else f"{v:.0f}"
    return f"{f(t['median'])} [{f(t['low'])}, {f(t['high'])}] ({t['reached']}/{t['of']})"


def to_json(summary: dict[str, Any], results: list[dict[str, Any]]) -> bytes:
    """The summary and every trial's result, as JSON bytes."""
    return (json.dumps({**summary, "trial_results": sorted(results, key=lambda r: r["key"])},
                       indent=2) + "\n").encode()
