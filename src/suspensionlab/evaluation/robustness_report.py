"""Reporting the robustness protocol: text tables, the JSON documents, the figures.

One controller (`evaluate --protocol robustness`): per scenario, a row per condition with
each metric's % change against passive in that condition and against the controller's
nominal value, then the worst condition of each metric. Many controllers (`compare
--protocol robustness`): per scenario, a row per controller with each metric's nominal
change, worst change and worst condition. JSON layouts: docs/formats.md, "Robustness
JSON" and "Robustness comparison JSON".
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path

from .._version import __version__
from .metrics import METRICS
from .report import CHANGE_DEFINITION, _clean
from .robustness import METRIC_KEYS, RobustnessResult

FORMAT = "suspensionlab-robustness"
COMPARISON_FORMAT = "suspensionlab-robustness-comparison"
FORMAT_VERSION = 1
HEADINGS = {"mean_abs_v_b": "mean|ẋb|", "mean_abs_a_b": "mean|ẍb|", "wk_rms_a_b": "Wk a_w",
            "rms_deflection": "RMS defl", "rms_tyre_load_ratio": "RMS tyre"}
"""Column headings of `METRIC_KEYS`."""
DEFINITIONS = {
    "change_pct": CHANGE_DEFINITION + ", passive driven on the same car in the same condition",
    "change_vs_nominal_pct": "100·(controller in the condition − controller nominal)/"
                             "controller nominal [%]; positive = worse than nominal",
    "grid": "one factor changed from nominal at a time (combined: every factor at its "
            "largest level, not part of the worst case); the controller is the nominal "
            "car's, unchanged",
    "noise": "Gaussian noise on every measured observation column, σ = noise_fraction × "
             "that column's RMS under passive on the scenario's roads (passive_rms), seeded",
    "worst": "per metric, the one-factor condition with the largest change_pct (every "
             "metric here is lower-is-better)",
}


def _pct(v: float | None, width: int = 8) -> str:
    return f"{'n/a':>{width}}" if v is None or not math.isfinite(v) else f"{v:>+{width}.1f}"


def format_robustness(result: RobustnessResult) -> str:
    """Per scenario: a row per condition, each metric's % vs passive / % vs nominal; the
    worst condition of each metric below."""
    w0, w = 16, 17
    lines = [f"Robustness of {result.controller}: % change vs passive in the same "
             f"condition / vs its own nominal value (negative = better), K = {result.k} "
             "roads per scenario; one factor changed at a time (combined: all at their "
             "largest, not in the worst case)."]
    for sc in result.scenarios:
        lines += ["", f"{sc.label} ({sc.name}): {sc.speed:g} m/s, {sc.steps} steps of "
                  f"{sc.dt:g} s, {sc.substeps} road sample(s) per step",
                  f"{'condition':<{w0}}" + "".join(f"{HEADINGS[m]:>{w}}" for m in METRIC_KEYS)]
        for c in result.conditions:
            cells = [f"{_pct(result.change(sc.name, c.name, m))} /"
                     f"{_pct(result.change_vs_nominal(sc.name, c.name, m))}"
                     for m in METRIC_KEYS]
            lines.append(f"{c.name:<{w0}}" + "".join(f"{x:>{w}}" for x in cells))
        worst = [result.worst(sc.name, m) for m in METRIC_KEYS]
        lines.append(f"{'worst (vs pass.)':<{w0}}" + "".join(
            f"{_pct(v):>{w}}" for _, v in worst))
        lines.append(f"{'worst condition':<{w0}}" + "".join(f"{n:>{w}}" for n, _ in worst))
    return "\n".join(lines)


def format_robustness_comparison(results: Sequence[RobustnessResult]) -> str:
    """Per scenario: a row per controller, each metric's nominal and worst % change vs
    passive and the worst condition."""
    w_name = max(12, *(len(r.controller) for r in results)) + 2
    w = 30
    first = results[0]
    lines = [f"Robustness comparison, K = {first.k} roads per scenario: per metric the % "
             "change vs passive nominal → worst over the one-factor grid [worst condition] "
             "(negative = reduction)."]
    for sc in first.scenarios:
        lines += ["", f"{sc.label} ({sc.name}): {sc.speed:g} m/s, {sc.steps} steps of "
                  f"{sc.dt:g} s",
                  f"{'controller':<{w_name}}" + "".join(f"{HEADINGS[m]:>{w}}"
                                                        for m in METRIC_KEYS)]
        for r in results:
            cells = []
            for m in METRIC_KEYS:
                name, v = r.worst(sc.name, m)
                cells.append(f"{_pct(r.change(sc.name, 'nominal', m), 6).strip()} → "
                             f"{_pct(v, 6).strip()} [{name}]")
            lines.append(f"{r.controller:<{w_name}}" + "".join(f"{x:>{w}}" for x in cells))
    return "\n".join(lines)


def _scenarios_json(result: RobustnessResult, figure: str | None = None) -> dict:
    out = {}
    for sc in result.scenarios:
        conds = {}
        for c in result.conditions:
            conds[c.name] = {m: {"controller": result.values[sc.name][c.name][m],
                                 "passive": result.passive[sc.name][c.name][m],
                                 "change_pct": result.change(sc.name, c.name, m),
                                 "change_vs_nominal_pct":
                                     result.change_vs_nominal(sc.name, c.name, m)}
                             for m in METRICS}
        worst = {}
        for m in METRICS:
            name, v = result.worst(sc.name, m)
            worst[m] = {"condition": name, "change_pct": v,
                        "nominal_change_pct": result.change(sc.name, "nominal", m)}
        out[sc.name] = {"label": sc.label, "speed": sc.speed, "dt": sc.dt, "steps": sc.steps,
                        "substeps": sc.substeps, "k": sc.k,
                        "seeds": None if sc.seeds is None else list(sc.seeds),
                        "passive_rms": result.rms[sc.name], "conditions": conds,
                        "worst": worst}
    return out


def _conditions_json(result: RobustnessResult) -> dict:
    return {c.name: {"factor": c.factor, "value": c.value, "unit": c.unit,
                     "delay_s": c.delay_s, "lag_s": c.lag_s,
                     "noise_fraction": c.noise_fraction, "mass_change": c.mass_change,
                     "nonlinear": c.nonlinear} for c in result.conditions}


def _header(result: RobustnessResult, fmt: str, command: str | None) -> dict:
    return {
        "format": fmt,
        "format_version": FORMAT_VERSION,
        "suspensionlab_version": __version__,
        "command": command,
        "protocol": "robustness",
        "k": result.k,
        "vehicle": result.vehicle.name,
        "params": dataclasses.asdict(result.vehicle.params),
        "definitions": {**DEFINITIONS, "metrics": {m: {"unit": u, "definition": d}
                                                    for m, (u, d) in METRICS.items()}},
        "conditions": _conditions_json(result),
    }


def robustness_json(result: RobustnessResult, policy: str | None = None,
                    figure: str | None = None, command: str | None = None) -> dict:
    """One controller's robustness document (JSON-ready, NaN → null); `command` is the
    command line that produced it (`common.provenance.command_line`), None from Python."""
    doc = _header(result, FORMAT, command)
    doc.update({"controller": result.controller, "policy": policy, "figure": figure,
                "scenarios": _scenarios_json(result)})
    return _clean(doc)


def robustness_comparison_json(results: Sequence[RobustnessResult],
                               figure: str | None = None, command: str | None = None) -> dict:
    """Many controllers' robustness on the same roads and grid (JSON-ready); `command` as
    in `robustness_json`."""
    doc = _header(results[0], COMPARISON_FORMAT, command)
    doc.update({"figure": figure,
                "controllers": {r.controller: _scenarios_json(r) for r in results}})
    return _clean(doc)


def write_robustness_figure(result: RobustnessResult, path: str | Path) -> Path:
    """Degradation curves of one controller (`plots.robustness_curves`)."""
    from . import plots  # matplotlib only here

    return plots.robustness_curves(result, path, METRIC_KEYS, HEADINGS)


def write_robustness_heatmap(results: Sequence[RobustnessResult], path: str | Path) -> Path:
    """Controllers × conditions heat map of the change vs passive (`plots.robustness_heatmap`)."""
    from . import plots  # matplotlib only here

    return plots.robustness_heatmap(results, path, METRIC_KEYS[:2], HEADINGS)
