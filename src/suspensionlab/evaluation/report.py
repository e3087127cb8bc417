"""Reporting an `EvaluationResult`: console tables, the JSON document, figures.

The JSON keys are documented in docs/formats.md, section "Evaluation JSON"; the
tests check the document against that section.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._version import __version__
from ..controllers.policy import atomic_write_bytes
from ..vehicle.fmu_map import fmu_fields
from .comfort import COMFORT_SCALE, comfort_category
from .metrics import METRIC_NAMES, METRICS, SETTLING_DEFINITION, percent_change
from .protocols import SEED_TABLE_II, STANDARD_CLASSES, STANDARD_SPEEDS
from .runner import EvaluationResult, ScenarioResult

FORMAT = "suspensionlab-evaluation"
FORMAT_VERSION = 2
"""2: true-time accelerations; the seed-sampled ones as ``sampled_*``; seed_change_pct keyed
by the like-for-like (seed-sampled) metric."""
TABLE_II_ROWS = (
    ("mean_abs_v_b", "% velocity, overall (mean |ẋ_b|)"),
    ("q3_abs_v_b", "% velocity, Q3 (75th pct |ẋ_b|)"),
    ("sampled_mean_abs_a_b", "% acceleration, overall (mean |ẍ_b|), seed-sampled"),
    ("sampled_q3_abs_a_b", "% acceleration, Q3 (75th pct |ẍ_b|), seed-sampled"),
)
"""Rows of the seed's Table II as the seed measures them (ẍ_b sampled where the setting
switches: like for like with its printed numbers): (metric, row label)."""
EXTRA_ROWS = (
    ("top25_abs_v_b", "% velocity, mean of top 25 %"),
    ("sampled_top25_abs_a_b", "% acceleration, mean of top 25 %, seed-sampled"),
)
"""What the paper's text describes, printed below Table II's rows (no seed value)."""
TRUE_TIME_ROWS = (
    ("mean_abs_v_b", "% velocity, overall (mean |ẋ_b|)"),
    ("q3_abs_v_b", "% velocity, Q3 (75th pct |ẋ_b|)"),
    ("mean_abs_a_b", "% acceleration, overall (mean |ẍ_b|)"),
    ("q3_abs_a_b", "% acceleration, Q3 (75th pct |ẍ_b|)"),
    ("top25_abs_v_b", "% velocity, mean of top 25 %"),
    ("top25_abs_a_b", "% acceleration, mean of top 25 %"),
)
"""Table II's rows with ẍ_b in true time (the integrator's grid): the honest numbers."""
SEED_KEY = {"mean_abs_v_b": "mean_abs_v_b", "q3_abs_v_b": "q3_abs_v_b",
            "sampled_mean_abs_a_b": "mean_abs_a_b", "sampled_q3_abs_a_b": "q3_abs_a_b"}
"""Our like-for-like metric → the key of the seed's value in `SEED_TABLE_II`."""
CHANGE_DEFINITION = ("100·(controller − passive)/passive on the same roads [%]; negative = "
                     "reduction; 0 when both are 0, null when only passive is 0")
_STANDARD_ROWS = ("mean_abs_a_b", "sampled_mean_abs_a_b", "rms_a_b", "wk_rms_a_b", "vdv",
                  "rms_deflection", "max_abs_deflection", "rms_tyre_load_ratio",
                  "tyre_liftoff_samples", "tyre_liftoff_fraction", "bump_stop_contacts",
                  "mean_actuator_power", "wk_rms_a_seat",
                  "we_rms_a_pitch", "we_rms_a_roll", "vibration_total_value")

CORNER_COLUMNS = tuple((m, METRIC_NAMES[m], scale, unit, fmt) for m, scale, unit, fmt in (
    ("rms_deflection", 1000.0, "mm", ".1f"), ("max_abs_deflection", 1000.0, "mm", ".1f"),
    ("rms_tyre_load_ratio", 1.0, "-", ".3f"), ("tyre_liftoff_samples", 1.0, "-", ".0f")))
"""A car's per-corner table: (metric, heading, display scale, display unit, format)."""


def _pct(v: float | None) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:+.2f}"


def _num(v: float) -> str:
    if not math.isfinite(v):
        return "n/a"
    return f"{v:.0f}" if v == int(v) and abs(v) >= 1 else f"{v:.4g}"


def _blocks(items: Sequence, size: int) -> list[Sequence]:
    return [items[i:i + size] for i in range(0, len(items), size)] or [items]


def format_table_ii(result: EvaluationResult, columns: int = 4) -> str:
    """The seed's Table II layout twice: seed-sampled (ours beside the seed's, like for like)
    and in true time; % change vs passive, columns per scenario."""
    steps = sorted({(r.scenario.steps, r.scenario.dt) for r in result.results})
    timing = (f"{steps[0][0]} steps of {steps[0][1]:g} s" if len(steps) == 1
              else "steps per scenario below")
    head = (f"Table II: {result.controller} vs passive, % change (negative = reduction), "
            f"protocol {result.protocol}, K = {result.k}, {timing}")
    sampled = _table(result, columns, TABLE_II_ROWS + EXTRA_ROWS, seed=True)
    true_time = _table(result, columns, TRUE_TIME_ROWS, seed=False)
    return "\n".join([head, "", "seed-sampled: ẍ_b at the instant each setting switches in, "
                      "as the seed measures it (like for like with its numbers)", *sampled, "",
                      "true time: ẍ_b on the integrator's grid (time averages)", *true_time])


def _table(result: EvaluationResult, columns: int, rows, seed: bool) -> list[str]:
    lines: list[str] = []
    with_seed = seed and any(r.scenario.name in SEED_TABLE_II for r in result.results)
    sub = ("ours", "seed") if with_seed else ("ours",)
    w0 = 40
    w = max(9, *(-(-(len(r.scenario.label) + 2) // len(sub)) for r in result.results))
    cw = w * len(sub)
    for block in _blocks(result.results, columns):
        lines.append("")
        lines.append(" " * w0 + "".join(f"{r.scenario.label:>{cw}}" for r in block))
        lines.append(f"{'metric':<{w0}}" + "".join("".join(f"{s:>{w}}" for s in sub)
                                                  for _ in block))
        for key, label in rows:
            cells = []
            for r in block:
                cells.append(f"{_pct(r.change[key]):>{w}}")
                if with_seed:
                    value = SEED_TABLE_II.get(r.scenario.name, {}).get(SEED_KEY.get(key, ""))
                    cells.append(f"{'—' if value is None else _pct(value):>{w}}")
            lines.append(f"{label.replace(', seed-sampled', ''):<{w0}}" + "".join(cells))
    return lines


def _mean_settled(s: np.ndarray) -> list[float | None]:
    """Mean settling time over runs per hump; None if any run did not settle."""
    return [None if np.isnan(col).any() else float(col.mean()) for col in s.T]


def format_corner_table(names: Sequence[str], corners: Sequence[dict], w_name: int,
                        label: str = "controller") -> list[str]:
    """A car's per-corner metrics, one row per name and a column per corner under each
    metric of `CORNER_COLUMNS` (corners: {corner: {metric: value}} per row)."""
    corner_names = list(corners[0]) if corners and corners[0] else []
    if not corner_names:
        return []
    w = 7
    group = w * len(corner_names)
    heads = [f"{h} [{u}]" for _, h, _, u, _ in CORNER_COLUMNS]
    gw = max(group, *(len(h) + 2 for h in heads))
    lines = [f"{'':<{w_name}}" + "".join(f"{h:>{gw}}" for h in heads),
             f"{label:<{w_name}}" + "".join(
                 f"{''.join(f'{c:>{w}}' for c in corner_names):>{gw}}" for _ in heads)]
    for name, cs in zip(names, corners, strict=True):
        cells = []
        for m, _, scale, _, fmt in CORNER_COLUMNS:
            vals = [cs.get(c, {}).get(m) for c in corner_names]
            txt = "".join(f"{'n/a':>{w}}" if v is None or not math.isfinite(v)
                          else f"{v * scale:>{w}{fmt}}" for v in vals)
            cells.append(f"{txt:>{gw}}")
        lines.append(f"{name:<{w_name}}" + "".join(cells))
    return lines


def format_metrics(result: EvaluationResult) -> str:
    """The standard metrics per scenario: controller, passive and % change."""
    lines = ["", f"Metrics per scenario, controller = {result.controller}"]
    for r in result.results:
        sc = r.scenario
        lines += ["", f"{sc.label} ({sc.name}): {sc.speed:g} m/s, {sc.steps} steps of "
                  f"{sc.dt:g} s, {sc.substeps} road sample(s) per step, K = {sc.k}",
                  f"  {'metric':<30}{'unit':<10}{'controller':>14}{'passive':>14}"
                  f"{'change %':>11}"]
        for key in _STANDARD_ROWS:
            lines.append(f"  {METRIC_NAMES[key]:<30}{METRICS[key][0]:<10}"
                         f"{_num(r.metrics[key]):>14}{_num(r.passive_metrics[key]):>14}"
                         f"{_pct(r.change[key]):>11}")
        for j, (c, p) in enumerate(zip(_mean_settled(r.settling),
                                       _mean_settled(r.passive_settling), strict=True)):
            ch = None if c is None or p is None else percent_change(c, p)
            lines.append(f"  {f'settling after hump {j + 1}':<30}{'s':<10}"
                         f"{'unsettled' if c is None else f'{c:.2f}':>14}"
                         f"{'unsettled' if p is None else f'{p:.2f}':>14}{_pct(ch):>11}")
        if r.corners:
            lines += ["", "  per corner (controller, then passive):"]
            names = [result.controller, "passive"]
            corners = [{c: {m: v["controller"] for m, v in ms.items()}
                        for c, ms in r.corners.items()},
                       {c: {m: v["passive"] for m, v in ms.items()}
                        for c, ms in r.corners.items()}]
            lines += ["  " + x for x in format_corner_table(names, corners, 28, "")]
        lines.append(f"  comfort (ISO 2631-1 Annex C): {result.controller}: "
                     f"{comfort_category(r.metrics['wk_rms_a_b'])}; passive: "
                     f"{comfort_category(r.passive_metrics['wk_rms_a_b'])}")
    if any(r.scenario.humps for r in result.results):
        lines += ["", f"Settling: {SETTLING_DEFINITION}."]
    return "\n".join(lines)


def wk_grid(result: EvaluationResult) -> tuple[list[str], list[float], np.ndarray, np.ndarray]:
    """Wk-RMS [m/s²] of the ISO cells as (classes, speeds, controller (C, S), passive (C, S))."""
    cells = {(r.scenario.road_class, r.scenario.speed): r for r in result.results
             if r.scenario.road_class is not None}
    classes = [c for c in STANDARD_CLASSES if any(k[0] == c for k in cells)]
    speeds = [v for v in STANDARD_SPEEDS if any(k[1] == v for k in cells)]
    ours = np.full((len(classes), len(speeds)), np.nan)
    ref = np.full_like(ours, np.nan)
    for i, c in enumerate(classes):
        for j, v in enumerate(speeds):
            if (c, v) in cells:
                ours[i, j] = cells[(c, v)].metrics["wk_rms_a_b"]
                ref[i, j] = cells[(c, v)].passive_metrics["wk_rms_a_b"]
    return classes, speeds, ours, ref


def format_wk_grid(result: EvaluationResult) -> str:
    """Wk-RMS per ISO class (rows) and speed (columns): controller / passive (% change)."""
    classes, speeds, ours, ref = wk_grid(result)
    if not classes or not speeds:
        return ""
    lines = [f"Wk-weighted RMS a_w [m/s²], {result.controller} / passive (% change)",
             f"{'class':<7}" + "".join(f"{f'{v:g} m/s':>28}" for v in speeds)]
    for i, c in enumerate(classes):
        cells = [f"{ours[i, j]:.3f} / {ref[i, j]:.3f} "
                 f"({_pct(percent_change(ours[i, j], ref[i, j]))})" for j in range(len(speeds))]
        lines.append(f"{c:<7}" + "".join(f"{s:>28}" for s in cells))
    return "\n".join(lines)


def format_report(result: EvaluationResult) -> str:
    """Table II, then the standard metrics, then (standard protocol) the Wk-RMS grid."""
    parts = [format_table_ii(result), format_metrics(result)]
    grid = format_wk_grid(result)
    if grid:
        parts += ["", grid]
    return "\n".join(parts)


def _clean(v):
    """JSON-safe: NaN/inf → None, numpy scalars → Python."""
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, (np.floating, float)):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    return v


def scenario_json(r: ScenarioResult, figure: str | None = None) -> dict:
    """The JSON object of one scenario (keys in docs/formats.md, "Evaluation JSON")."""
    sc = r.scenario
    c_settle, p_settle = _mean_settled(r.settling), _mean_settled(r.passive_settling)
    seed = SEED_TABLE_II.get(sc.name, {})
    return {
        "label": sc.label,
        "road": sc.roads[0].name,
        "speed": sc.speed,
        "dt": sc.dt,
        "steps": sc.steps,
        "substeps": sc.substeps,
        "k": sc.k,
        "seeds": None if sc.seeds is None else list(sc.seeds),
        "metrics": {m: {"controller": r.metrics[m], "passive": r.passive_metrics[m],
                        "change_pct": r.change[m]} for m in METRICS},
        "seed_change_pct": {m: seed.get(SEED_KEY[m]) for m, _ in TABLE_II_ROWS},
        "comfort": {"controller": comfort_category(r.metrics["wk_rms_a_b"]),
                    "passive": comfort_category(r.passive_metrics["wk_rms_a_b"])},
        "settling": {
            "humps": [list(h) for h in sc.humps],
            "controller_s": c_settle,
            "passive_s": p_settle,
            "change_pct": [None if c is None or p is None else percent_change(c, p)
                           for c, p in zip(c_settle, p_settle, strict=True)],
            "controller_unsettled": [int(np.isnan(col).sum()) for col in r.settling.T],
            "passive_unsettled": [int(np.isnan(col).sum()) for col in r.passive_settling.T],
        },
        "figure": figure,
        **({"corners": r.corners} if r.corners else {}),
    }


def to_json(result: EvaluationResult, policy: str | None = None,
            figures: dict[str, str] | None = None, command: str | None = None) -> dict:
    """The whole evaluation as a JSON-ready dict (NaN → null); `command` is the command line
    that produced it (`common.provenance.command_line`), None when called from Python."""
    figures = figures or {}
    doc = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "suspensionlab_version": __version__,
        "command": command,
        "protocol": result.protocol,
        "road_set": result.results[0].scenario.road_set,
        "controller": result.controller,
        "policy": policy,
        "k": result.k,
        "vehicle": result.vehicle.name,
        "params": dataclasses.asdict(result.vehicle.params),
        **fmu_fields(result.vehicle),
        "definitions": {
            "change_pct": CHANGE_DEFINITION,
            "settling": SETTLING_DEFINITION,
            "comfort_scale": [[lo, None if math.isinf(hi) else hi, label]
                              for lo, hi, label in COMFORT_SCALE],
            "metrics": {m: {"unit": u, "definition": d} for m, (u, d) in METRICS.items()},
        },
        "scenarios": {r.scenario.name: scenario_json(r, figures.get(r.scenario.name))
                      for r in result.results},
    }
    return _clean(doc)


def write_json(doc: dict, path: str | Path) -> Path:
    """Write a JSON document atomically (temp file, fsync, rename)."""
    text = json.dumps(doc, indent=2, ensure_ascii=False, allow_nan=False) + "\n"
    return atomic_write_bytes(path, text.encode("utf-8"))


def figure_name(scenario_name: str) -> str:
    """File name of a scenario's six-panel figure: "iso_C@20" → "iso_C_20mps.png"."""
    base, _, speed = scenario_name.partition("@")
    return f"{base}_{speed}mps.png" if speed else f"{base}.png"


def write_figures(result: EvaluationResult, directory: str | Path, run: int = 0
                  ) -> dict[str, str]:
    """Six-panel figure per scenario (passive and controller overlaid; for a half or full
    car its heave, pitch, roll and corner deflections), and for the standard protocol the
    Wk-RMS figure; returns {scenario name: file name} (plus "wk_rms")."""
    from . import plots  # matplotlib only here

    directory = Path(directory)
    out = {}
    car = result.vehicle.n_corners > 1
    quarter = []
    for r in result.results:
        name = figure_name(r.scenario.name)
        records, labels = [r.passive_record, r.record], ["passive", result.controller]
        title = f"{result.controller} vs passive: {r.scenario.label} (run {run})"
        if car:
            plots.car_panels(records, labels, directory / name, result.vehicle, run=run,
                             title=title)
        else:
            quarter.append((records, labels, directory / name, title))
        out[r.scenario.name] = name
    if quarter:                 # one figure drawn in turn (`plots.six_panels`)
        plots.six_panels(quarter, run=run, params=result.vehicle.params)
    classes, speeds, ours, ref = wk_grid(result)
    if classes and speeds:
        plots.wk_rms_figure(classes, speeds, ours, ref, directory / "wk_rms.png",
                            label=result.controller)
        out["wk_rms"] = "wk_rms.png"
    return out
