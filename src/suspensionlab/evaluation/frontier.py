"""The comfort frontier: every controller family on the paper protocol, with and without
road preview, and the road-aware optimum.

A *point* is one controller (one family, one preview horizon, one weight, one seed) on
the paper protocol's three scenarios (`protocols.paper_scenarios`: the single hump, the
multi-hump and ISO E, K roads each, against passive on the same roads). The families:

==================  ======================================================  ===============
family              points                                                  preview [s]
==================  ======================================================  ===============
skyhook-stiffness   the tuned law                                           0
LQR                 `ClippedLQR`, q_v swept (`LQR_Q_V`), the rest tuned     0
preview LQR         `PreviewLQR`, tuned weights, N = horizon/dt samples     `HORIZONS`
MPC                 `MPC`, H = max(N, 10) steps, N = horizon/dt; and        `HORIZONS` > 0
                    H = `MPC_CONTROL_H` with no preview (the control that
                    separates the longer horizon from the preview)          0
causal DDPG         policy files (fast preset; w_a swept, `DDPG_W_A`), and  0
                    the shipped `pretrained` (its own group)
preview DDPG        policy files (fast-preview at ``preview:N``, w_a =      > 0
                    `PREVIEW_DDPG_W_A`)
preview APG         the shipped `pretrained-preview` (analytic policy       1
                    gradient, `agents.apg`)
road-aware optimum  `agents.oracle`, objective weight W swept (mix:W,       the whole road
                    `ORACLE_WEIGHTS`)
==================  ======================================================  ===============

DDPG points come from trained runs, one folder per point named
``ddpg_h<horizon>_wa<w_a>_s<seed>`` holding ``best_policy.safetensors`` (`ddpg_run_id`;
`suspensionlab frontier --train` trains the missing ones of its grid, the fast and
fast-preview presets with that seed and w_a). Each point's metrics are written to
``<out>/points/<id>.json`` as soon as they are known, and a point whose file exists (for
the same K) is read back, not recomputed: a frontier run is resumable, and adding a point
costs only that point (a point whose policy file changed is recomputed). A cache file
that cannot be used (truncated, not JSON, not an object, a field of the wrong type, not
a regular file) is recomputed and rewritten, with a NOTICE on stderr: the cache heals,
as the oracle's does. A folder of the train dir whose name is not of that form
(``ddpg_h0_wa0.01_s0_old``) is skipped, with a NOTICE if it holds a policy.

Medians and spreads are over the seeds of a (family, horizon, weight) group. Metrics per
scenario: mean |ẋ_b|, Q3 |ẋ_b| [m/s]; mean and Q3 |ẍ_b| in true time and seed-sampled
[m/s²]; Wk a_w [m/s²]; RMS deflection [m] (`metrics.METRICS`), each absolute and as the
% change against passive.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import stat
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .._version import __version__
from ..common.files import atomic_write_bytes
from ..common.limits import memory_limit
from ..common.reading import read_json, read_regular_file
from ..common.validation import InputError, require
from ..roads.paper import PAPER_DT, SEED_TABLE_II

FORMAT = "suspensionlab-frontier"
FORMAT_VERSION = 1
"""frontier.json's layout (docs/formats.md, "Frontier JSON")."""
HORIZONS = (0.0, 0.1, 0.25, 0.5, 1.0)
"""Preview horizons of the frontier [s]."""
QUICK_HORIZONS = (0.0, 0.25, 0.5)
"""The quick subset's horizons [s]."""
LQR_Q_V = (100.0, 300.0, 734.7, 2000.0, 6000.0)
"""LQR weights of ẋ_b² swept [1/s²] (734.7 is the tuned one, `controllers.tuned`)."""
ORACLE_WEIGHTS = (0.0, 0.25, 0.5, 0.75, 1.0)
"""Road-aware optimum objective weights W of mix:W (W = 1: mean |ẋ_b| only, objective
"v_b"; 0: mean |ẍ_b| only, "a_b"; `agents.oracle.parse_objective`)."""
QUICK_ORACLE_WEIGHTS = (0.5, 1.0)
"""The quick subset's W."""
MPC_CONTROL_H = 50
"""Horizon H [steps] of the MPC point with no preview (0.5 s at dt = 0.01 s: the MPC at
0.5 s of preview without the preview)."""
DDPG_W_A = (0.01, 0.03, 0.1)
"""Reward weights w_a of |ẍ_b| of the causal DDPG grid (`--train`; 0.01 is the fast
preset's)."""
PREVIEW_DDPG_W_A = (0.01,)
"""Reward weights w_a of the preview DDPG grid (`--train`)."""
DDPG_SEEDS = (0, 1, 2, 3, 4)
"""Seeds of the DDPG grid (`--train`)."""
QUICK_DDPG_SEEDS = (0,)
"""Seeds of ``--quick --train`` (w_a = 0.01 only)."""
SCENARIOS = ("hump", "multihump", "iso_E")
"""The paper protocol's scenarios."""
METRICS = ("mean_abs_v_b", "q3_abs_v_b", "mean_abs_a_b", "q3_abs_a_b", "sampled_mean_abs_a_b",
           "sampled_q3_abs_a_b", "wk_rms_a_b", "rms_deflection")
"""Metrics kept per point and scenario."""
FAMILIES = ("skyhook-stiffness", "LQR", "causal DDPG", "preview LQR", "MPC", "preview DDPG",
            "preview APG", "road-aware optimum")
"""The families, in the tables' order."""
CAUSAL = ("skyhook-stiffness", "LQR", "causal DDPG", "preview LQR", "MPC", "preview DDPG")
"""Families with a causal member (those with horizon 0)."""
TABLE_II_COLUMNS = ("mean_abs_v_b", "q3_abs_v_b", "mean_abs_a_b", "q3_abs_a_b")
"""The seed's Table II columns (true-time names; seed-sampled ones prefixed sampled_)."""


@dataclass(frozen=True)
class Point:
    """One controller of the frontier."""

    id: str
    """File-safe identifier (the points/ file name)."""
    family: str
    """Family (module docstring)."""
    horizon: float
    """Preview horizon [s] (0 = causal; the road-aware optimum sees the whole road: inf)."""
    param: str
    """The swept weight, e.g. "q_v=734.7", "w_a=0.01", "W=0.5"; "" if none."""
    seed: int | None = None
    """Training seed (DDPG), else None."""
    source: str = ""
    """How it is built: a policy file path, "pretrained", or empty (from the fields)."""

    @property
    def group(self) -> tuple[str, float, str]:
        """(family, horizon, param): the seeds of a group are summarised together."""
        return self.family, self.horizon, self.param


def ddpg_run_id(horizon: float, w_a: float, seed: int) -> str:
    """The run folder name of a DDPG point."""
    return f"ddpg_h{horizon:g}_wa{w_a:g}_s{seed}"


def n_preview(horizon: float, dt: float = PAPER_DT) -> int:
    """Preview samples of a horizon [s] at one sample per control step."""
    return int(round(horizon / dt))


_NUMBER = r"[0-9]+(?:\.[0-9]*)?(?:e[-+]?[0-9]+)?"
_RUN_NAME = re.compile(rf"ddpg_h(?P<h>{_NUMBER})_wa(?P<w>{_NUMBER})_s(?P<s>[0-9]+)")


def parse_run_id(name: str) -> tuple[float, float, int] | None:
    """(horizon, w_a, seed) of a run folder name `ddpg_run_id` makes; None for any other."""
    m = _RUN_NAME.fullmatch(name)
    if m is None:
        return None
    h, w = float(m["h"]), float(m["w"])
    return (h, w, int(m["s"])) if math.isfinite(h) and math.isfinite(w) else None


def ddpg_points(train_dir: str | Path | None) -> list[Point]:
    """The DDPG points whose run folders hold a policy (``ddpg_h<horizon>_wa<w_a>_s<seed>``);
    a folder of another name is skipped (with a NOTICE if it holds a policy)."""
    if train_dir is None or not Path(train_dir).is_dir():
        return []
    out = []
    for run in sorted(Path(train_dir).glob("ddpg_h*_wa*_s*")):
        policy = run / "best_policy.safetensors"
        if not (run.is_dir() and policy.is_file() and (run / "summary.json").is_file()):
            continue
        parsed = parse_run_id(run.name)
        if parsed is None:
            print(f"NOTICE: {run}: not a frontier run name (ddpg_h<horizon>_wa<w_a>_s<seed>, "
                  "e.g. ddpg_h0.25_wa0.01_s3); skipped", file=sys.stderr)
            continue
        h, w, seed = parsed
        out.append(Point(run.name, "preview DDPG" if h > 0 else "causal DDPG", h,
                         f"w_a={w:g}", seed, str(policy)))
    return out


def mpc_steps(horizon: float, dt: float = PAPER_DT) -> int:
    """The MPC's horizon H [steps] at a preview horizon [s]: max(N, 10)."""
    return max(n_preview(horizon, dt), 10)


def plan(quick: bool = False, train_dir: str | Path | None = None, oracle: bool = True,
         pretrained: bool = True) -> list[Point]:
    """The points of a frontier run: the full grid, or the quick subset (`QUICK_HORIZONS`,
    two LQR weights, MPC at 0.25 s, the oracle at `QUICK_ORACLE_WEIGHTS`); the DDPG points
    are the trained runs found in `train_dir` (`ddpg_points`)."""
    horizons = QUICK_HORIZONS if quick else HORIZONS
    points = [Point("skyhook-stiffness", "skyhook-stiffness", 0.0, "")]
    for q_v in ((300.0, 734.7) if quick else LQR_Q_V):
        points.append(Point(f"lqr_qv{q_v:g}", "LQR", 0.0, f"q_v={q_v:g}"))
    for h in horizons:
        points.append(Point(f"preview-lqr_h{h:g}", "preview LQR", h, ""))
    for h in ((0.25,) if quick else horizons):
        if h > 0:
            points.append(Point(f"mpc_h{h:g}", "MPC", h, f"H={mpc_steps(h)}"))
    if not quick:
        points.append(Point(f"mpc_h0_H{MPC_CONTROL_H}", "MPC", 0.0, f"H={MPC_CONTROL_H}"))
    if pretrained:
        # The shipped policy is the fast preset, w_a = 0.01, seed 2 (data/pretrained
        # provenance); its own group, so a trained seed 2 is not counted twice.
        points.append(Point("pretrained", "causal DDPG", 0.0, "pretrained", 2, "pretrained"))
        # The shipped preview policy: 1 s of preview, seed 0 (its provenance JSON).
        points.append(Point("pretrained-preview", "preview APG", 1.0, "pretrained", 0,
                            "pretrained-preview"))
    points += ddpg_points(train_dir)
    if oracle:
        for w in (QUICK_ORACLE_WEIGHTS if quick else ORACLE_WEIGHTS):
            points.append(Point(f"oracle_W{w:g}", "road-aware optimum", math.inf, f"W={w:g}"))
    return points


def select(points: list[Point], only: str | None = None, exclude: str | None = None
           ) -> list[Point]:
    """The points whose ids are in `only` (comma-separated; all if None) and not in
    `exclude`; an unknown id is an `InputError`."""
    ids = [p.id for p in points]
    out = points
    for field, text, keep in (("--only", only, True), ("--exclude", exclude, False)):
        if text is None:
            continue
        names = [n.strip() for n in text.split(",") if n.strip()]
        bad = [n for n in names if n not in ids]
        require(not bad, field, ",".join(bad), f"point ids of this plan: {', '.join(ids)}")
        out = [p for p in out if (p.id in names) == keep]
    require(bool(out), "points", "none left", "at least one point (check --only/--exclude)")
    return out


def build(point: Point, dt: float = PAPER_DT):
    """The controller of a point (the oracle's: its objective name, for `compare`)."""
    from ..controllers.lqr import ClippedLQR
    from ..controllers.mpc import MPC
    from ..controllers.preview_lqr import PreviewLQR
    from ..controllers.registry import make_controller

    if point.family == "road-aware optimum":
        w = float(point.param.split("=")[1])
        return "oracle:" + {1.0: "v_b", 0.0: "a_b"}.get(w, f"mix:{w:g}")
    if point.source:
        ctrl = make_controller(point.source)
        ctrl.name = point.id
        return ctrl
    if point.family == "skyhook-stiffness":
        return make_controller("skyhook-stiffness")
    if point.family == "LQR":
        return ClippedLQR(q_v=float(point.param.split("=")[1]), name=point.id)
    n = n_preview(point.horizon, dt)
    if point.family == "preview LQR":
        return PreviewLQR(n_preview=n, dt=dt, name=point.id)
    if point.family == "MPC":
        steps = int(point.param.split("=")[1]) if point.param else mpc_steps(point.horizon, dt)
        return MPC(horizon=steps, n_preview=n, dt=dt, name=point.id)
    raise InputError(f"frontier point {point.id!r}: unknown family {point.family!r}")


def _entry(metrics: dict, change: dict) -> dict:
    return {sc: {m: {"value": float(metrics[sc][m]), "change_pct": float(change[sc][m])}
                 for m in METRICS} for sc in metrics}


def run_point(point: Point, k: int, out_dir: str | Path, passive=None,
              oracle_cache: str | Path | None = None, progress: bool = False) -> dict:
    """The point's metrics per scenario (cached in ``<out>/points/<id>.json`` for this K);
    `progress`: the comparison's bar for an optimum point (`run` shows its own instead)."""
    from .compare import compare
    from .runner import evaluate

    path = Path(out_dir) / "points" / f"{point.id}.json"
    digest = _digest(point)
    cached = _cached(path)
    if (cached is not None and cached["k"] == k and cached["point"] == _point_json(point)
            and cached["source_sha256"] == digest):
        return cached
    t0 = time.perf_counter()
    ctrl = build(point)
    if isinstance(ctrl, str):
        comp = compare([ctrl], "paper", k, cache_dir=oracle_cache, progress=progress)
        row = comp.rows[0]
        scenarios = _entry(row.metrics, row.change)
    else:
        res = evaluate(ctrl, "paper", k, passive=passive)
        scenarios = _entry({r.scenario.name: r.metrics for r in res.results},
                           {r.scenario.name: r.change for r in res.results})
    doc = {"point": _point_json(point), "k": k, "source_sha256": digest,
           "seconds": time.perf_counter() - t0, "scenarios": scenarios}
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        mode = None
    if mode is not None and not stat.S_ISREG(mode):
        print(f"NOTICE: {path}: not a regular file; the point is not cached", file=sys.stderr)
    else:
        atomic_write_bytes(path, json.dumps(doc, indent=1, allow_nan=True).encode())
    return doc


def _cached(path: Path) -> dict | None:
    """The cache file of a point, checked; None if missing or (with a NOTICE) unusable."""
    if not os.path.lexists(path):
        return None
    try:
        doc = read_json(path, "a frontier point's cache file (JSON)")
        check_point_doc(doc)
    except (InputError, OSError) as exc:
        text = str(exc) if isinstance(exc, InputError) else f"{path}: {exc.strerror or exc}"
        if isinstance(exc, InputError) and not text.startswith(str(path)):
            text = f"{path}: {text}"
        print(f"NOTICE: {text}; the point is recomputed", file=sys.stderr)
        return None
    return doc


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_point_doc(doc: object) -> None:
    """`InputError` unless `doc` has the layout `run_point` writes (the keys and types
    that `summarise` and `table_ii` read)."""
    def bad(name: str, value: object, allowed: str) -> InputError:
        shown = value if not isinstance(value, (dict, list)) else f"<{type(value).__name__}>"
        return InputError(f"{name} = {shown!r}: must be {allowed}")

    if not isinstance(doc, dict):
        raise bad("the document", doc, "an object")
    for key, ok, allowed in (
            ("point", isinstance(doc.get("point"), dict), "an object"),
            ("k", isinstance(doc.get("k"), int) and not isinstance(doc.get("k"), bool),
             "an integer"),
            ("source_sha256", doc.get("source_sha256") is None
             or isinstance(doc.get("source_sha256"), str), "null or a hex digest"),
            ("seconds", _is_number(doc.get("seconds")), "a number [s]"),
            ("scenarios", isinstance(doc.get("scenarios"), dict) and doc.get("scenarios"),
             "an object of scenario → metrics")):
        if not ok:
            raise bad(key, doc.get(key), allowed)
    point = doc["point"]
    for key in ("id", "family", "param"):
        if not isinstance(point.get(key), str):
            raise bad(f"point.{key}", point.get(key), "a string")
    if not (point.get("horizon") is None or _is_number(point.get("horizon"))):
        raise bad("point.horizon", point.get("horizon"), "a number or null")
    for sc, metrics in doc["scenarios"].items():
        if not isinstance(metrics, dict):
            raise bad(f"scenarios.{sc}", metrics, "an object of metric → value, change_pct")
        for m in METRICS:
            cell = metrics.get(m)
            if not (isinstance(cell, dict) and _is_number(cell.get("value"))
                    and _is_number(cell.get("change_pct"))):
                raise bad(f"scenarios.{sc}.{m}", cell, "{value: number, change_pct: number}")


def _digest(point: Point) -> str | None:
    """SHA-256 of a point's policy file (a retrained policy is a new point), else None."""
    if not point.source or not Path(point.source).is_file():
        return None
    data = read_regular_file(point.source, "a policy file", memory_limit())
    return hashlib.sha256(data).hexdigest()


def _point_json(point: Point) -> dict:
    d = asdict(point)
    d["horizon"] = None if math.isinf(point.horizon) else point.horizon
    return d


def run(points: list[Point], k: int, out_dir: str | Path,
        oracle_cache: str | Path | None = None, progress: bool = False) -> dict:
    """Every point (cached ones read back), their group summaries and the Table II cells.

    `progress`: one bar on stderr over the points (a cached one counts at once)."""
    from tqdm import tqdm

    from .runner import baseline

    require(isinstance(k, int) and k >= 1, "k", k, "an integer >= 1")
    results = []
    with tqdm(total=len(points), desc="frontier", unit="point", file=sys.stderr,
              disable=not progress, leave=False) as bar:
        bar.set_postfix_str("passive")
        passive = baseline("paper", k)
        for p in points:
            bar.set_postfix_str(p.id)
            results.append(run_point(p, k, out_dir, passive, oracle_cache))
            bar.update(1)
    passive_metrics = {sc.name: {m: float(v[m]) for m in METRICS}
                       for sc, v in zip(passive.scenarios, passive.metrics, strict=True)}
    return {"format": FORMAT, "format_version": FORMAT_VERSION,
            "suspensionlab_version": __version__,
            "protocol": "paper", "k": k, "dt": PAPER_DT, "passive": passive_metrics,
            "points": results, "groups": summarise(results), "table_ii": table_ii(results)}


def summarise(results: list[dict]) -> list[dict]:
    """Per (family, horizon, param) group and scenario: median, min and max of each metric's
    value and % change over the group's points (its seeds)."""
    groups: dict[tuple, list[dict]] = {}
    for r in results:
        p = r["point"]
        groups.setdefault((p["family"], p["horizon"], p["param"]), []).append(r)
    out = []
    for (family, horizon, param), members in groups.items():
        scen = {}
        for sc in members[0]["scenarios"]:
            scen[sc] = {}
            for m in METRICS:
                for key in ("value", "change_pct"):
                    v = np.array([x["scenarios"][sc][m][key] for x in members])
                    scen[sc].setdefault(m, {})[key] = {
                        "median": float(np.median(v)), "min": float(v.min()),
                        "max": float(v.max())}
        out.append({"family": family, "horizon": horizon, "param": param,
                    "n": len(members), "seeds": [x["point"]["seed"] for x in members],
                    "ids": [x["point"]["id"] for x in members], "scenarios": scen})
    return out


def _kind(point: dict) -> str:
    if point["family"] == "road-aware optimum":
        return "optimum"
    return "causal" if not point["horizon"] else "preview"


def table_ii(results: list[dict]) -> dict:
    """For each of the seed's Table II cells (scenario × column), the seed's value and the
    best causal, best preview and best road-aware-optimum point (lowest % change), true
    time and seed-sampled (the velocity columns are the same both ways)."""
    out: dict = {}
    for sc, cols in SEED_TABLE_II.items():
        out[sc] = {}
        for col in TABLE_II_COLUMNS:
            cell = {"seed": cols[col]}
            for basis, name in (("true_time", col), ("seed_sampled", (
                    "sampled_" + col) if "a_b" in col else col)):
                for kind in ("causal", "preview", "optimum"):
                    best = None
                    for r in results:
                        if _kind(r["point"]) != kind or sc not in r["scenarios"]:
                            continue
                        v = r["scenarios"][sc][name]["change_pct"]
                        if best is None or v < best[0]:
                            best = (v, r["point"]["id"])
                    cell[f"{kind}_{basis}"] = None if best is None else best[0]
                    cell[f"{kind}_{basis}_by"] = None if best is None else best[1]
            out[sc][col] = cell
    return out


def format_table_ii(doc: dict) -> str:
    """Text table of `table_ii`: one row per cell, true time / seed-sampled."""
    def f(v):
        return "—" if v is None else f"{v:+.2f}"

    lines = [f"Table II cells, % change vs passive (paper protocol, K = {doc['k']}); "
             "true time / seed-sampled",
             f"{'cell':<24} {'seed':>8} {'best causal':>17} {'best preview':>17} "
             f"{'road-aware opt.':>17}"]
    for sc, cols in doc["table_ii"].items():
        for col, c in cols.items():
            row = [f"{sc} {col}".ljust(24), f"{c['seed']:+8.2f}"]
            for kind in ("causal", "preview", "optimum"):
                row.append(f"{f(c[kind + '_true_time'])} / {f(c[kind + '_seed_sampled'])}"
                           .rjust(17))
            lines.append(" ".join(row))
    return "\n".join(lines)


def format_frontier(doc: dict) -> str:
    """Text table of the groups: median (min … max over seeds) % change per scenario."""
    lines = [f"Frontier, paper protocol, K = {doc['k']}: % change vs passive, median over "
             "seeds (min … max); a_b in true time",
             f"{'family':<19} {'h [s]':>5} {'param':<11} {'n':>2}  " + "  ".join(
                 f"{sc + ' v_b / a_b':<27}" for sc in SCENARIOS)]
    for g in sorted_groups(doc):
        h = "all" if g["horizon"] is None else f"{g['horizon']:g}"
        cells = []
        for sc in SCENARIOS:
            s = g["scenarios"].get(sc)
            if s is None:
                cells.append(" " * 27)
                continue
            v, a = s["mean_abs_v_b"]["change_pct"], s["mean_abs_a_b"]["change_pct"]
            text = f"{v['median']:+.2f} / {a['median']:+.2f}"
            if g["n"] > 1:
                text += f" (±{max(v['max'] - v['min'], a['max'] - a['min']) / 2:.2f})"
            cells.append(f"{text:<27}")
        lines.append(f"{g['family']:<19} {h:>5} {g['param']:<11} {g['n']:>2}  "
                     + "  ".join(cells))
    return "\n".join(lines)


def param_value(param: str) -> float | None:
    """The number of a weight "name=value" (None for "" or a name such as "pretrained")."""
    try:
        return float(param.split("=", 1)[1])
    except (IndexError, ValueError):
        return None


def sorted_groups(doc: dict) -> list[dict]:
    """The groups by family (`FAMILIES` order), preview horizon (the whole road last) and
    weight value."""
    def key(g):
        v = param_value(g["param"])
        fam = FAMILIES.index(g["family"]) if g["family"] in FAMILIES else len(FAMILIES)
        return (fam, g["family"], math.inf if g["horizon"] is None else g["horizon"],
                math.inf if v is None else v, g["param"])

    return sorted(doc["groups"], key=key)


def groups_markdown(doc: dict, scenarios=SCENARIOS) -> str:
    """The groups as a Markdown table (BENCHMARKS): per scenario the % change of mean
    |ẋ_b| and true-time mean |ẍ_b|, Wk a_w [m/s²] and RMS deflection [mm], each the median
    over seeds with (min … max) when there are several; passive's values last."""
    def cell(s, m, kind, scale, fmt, n):
        x = s[m][kind]
        text = format(x["median"] * scale, fmt)
        if n > 1:
            text += f" ({format(x['min'] * scale, fmt)} … {format(x['max'] * scale, fmt)})"
        return text

    cols = []
    for sc in scenarios:
        cols += [f"{sc} Δ mean\\|ẋ_b\\| [%]", f"{sc} Δ mean\\|ẍ_b\\| [%]",
                 f"{sc} a_w [m/s²]", f"{sc} RMS defl [mm]"]
    lines = ["| family | preview [s] | weight | seeds | " + " | ".join(cols) + " |",
             "|---|---|---|---|" + "---:|" * len(cols)]
    for g in sorted_groups(doc):
        h = "whole road" if g["horizon"] is None else f"{g['horizon']:g}"
        seeds = ",".join(str(x) for x in g["seeds"]) if g["seeds"][0] is not None else "—"
        row = [g["family"], h, g["param"] or "—", seeds]
        for sc in scenarios:
            s = g["scenarios"][sc]
            row += [cell(s, "mean_abs_v_b", "change_pct", 1.0, "+.2f", g["n"]),
                    cell(s, "mean_abs_a_b", "change_pct", 1.0, "+.2f", g["n"]),
                    cell(s, "wk_rms_a_b", "value", 1.0, ".3f", g["n"]),
                    cell(s, "rms_deflection", "value", 1000.0, ".1f", g["n"])]
        lines.append("| " + " | ".join(row) + " |")
    row = ["passive", "—", "—", "—"]
    for sc in scenarios:
        ref = doc["passive"][sc]
        row += ["0", "0", f"{ref['wk_rms_a_b']:.3f}", f"{ref['rms_deflection'] * 1000:.1f}"]
    lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def table_ii_markdown(doc: dict) -> str:
    """`table_ii` as a Markdown table (docs/results, BENCHMARKS): true time / seed-sampled."""
    def f(v):
        return "—" if v is None else f"{v:+.2f}"

    names = {"mean_abs_v_b": "mean \\|ẋ_b\\|", "q3_abs_v_b": "Q3 \\|ẋ_b\\|",
             "mean_abs_a_b": "mean \\|ẍ_b\\|", "q3_abs_a_b": "Q3 \\|ẍ_b\\|"}
    lines = ["| cell | seed | best causal | best preview | road-aware optimum |",
             "|---|---:|---:|---:|---:|"]
    for sc, cols in doc["table_ii"].items():
        for col, c in cols.items():
            row = [f"{sc} {names[col]}", f"{c['seed']:+.2f}"]
            for kind in ("causal", "preview", "optimum"):
                t, s = c[kind + "_true_time"], c[kind + "_seed_sampled"]
                by = c[kind + "_true_time_by"]
                text = f(t) if "v_b" in col else f"{f(t)} / {f(s)}"
                row.append(text + ("" if by is None else f" ({by})"))
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)
