"""Many controllers and the road-aware optimum on one protocol, one table (`compare`'s library).

Every controller (passive, the classic laws, learned policies by name or
path) is evaluated with `evaluation.evaluate` on the same roads, passive
simulated once. ``oracle`` adds the road-aware optimum (best found), one row per
objective (default ``oracle:v_b`` and ``oracle:a_b``: mean |ẋ_b| and true-time mean
|ẍ_b|): for each scenario the whole (k_a, c_a) sequence of every road is optimised
with the road known (`agents.oracle`, box-bounded L-BFGS-B with the exact adjoint,
imported only then), from passive and from every causal controller's sequence on the
same roads (`warm_start_names`), cached in the folder the caller names (the CLI's
``--cache-dir``), and replayed in the numpy simulator, so its numbers come from the same
simulation as every other row. It is a local optimum: at least as good as each of those
controllers on the objective it optimised, the best found, not a limit; each row says which
column it optimised, and its optimality evidence (spread between starts, projected-gradient
norm) is in ``info``.

Output: per scenario, one table with a row per controller and as columns the
seed's four metrics (% change vs passive) and the standard ones (absolute);
optionally the JSON document (`comparison_json`) and a trade-off figure
(Wk-weighted RMS a_w against RMS deflection and against RMS dynamic tyre
load, one point per controller, one row of panels per scenario).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .._version import __version__
from ..common.validation import InputError, require
from ..controllers.base import Controller
from ..controllers.registry import (
    CAR_NAMES,
    CLASSIC_NAMES,
    CONTROLLER_NAMES,
    PREVIEW_NAMES,
    make_controller,
)
from ..rollout.protocols import check_fits
from ..vehicle.fmu_map import fmu_fields
from ..vehicle.model import VehicleModel
from ..vehicle.registry import resolve_vehicle
from .defaults import DEFAULT_FIGURE_SCENARIOS, DEFAULT_ORACLE_OBJECTIVES
from .metrics import METRICS
from .protocols import DEFAULT_K, Scenario
from .report import format_corner_table

FORMAT = "suspensionlab-comparison"
FORMAT_VERSION = 2
ORACLE = "oracle"
ORACLE_ITERATIONS = {"paper": 150, "standard": 100}
"""L-BFGS-B iterations per continuation stage and start unless asked: the standard
protocol's 10 road sub-steps per step make each evaluation ten times dearer, and 100
iterations reach its optimum to about 2e-4 relative (BENCHMARKS.md)."""
ORACLE_STANDARD = {"final_iterations": 30, "memory": 10}
"""The standard protocol's cheaper L-BFGS-B unless the iterations are asked: 30 iterations
of the exact stage (it starts at the smoothed stage's optimum) and 10 pairs of memory; on
iso_C@20 (K = 20) objective/passive within 1e-4 of 100 + 100 iterations with memory 20,
at 65 % of the evaluations (BENCHMARKS.md). The paper protocol keeps `OracleConfig`'s defaults."""
ORACLE_LABEL = "road-aware optimum (best found)"
"""What an oracle row is called in tables and documents (never a limit)."""


def warm_start_names(car: bool = False) -> tuple[str, ...]:
    """Every causal controller whose sequences on the same roads start the optimiser: the
    classic laws and the shipped policy (the optimum keeps the best, starts included, so it
    is never worse than any of them on its objective); on a car (``car``) the classic laws
    per corner, CarLQR and modal skyhook (the shipped policy is the quarter car's)."""
    from ..controllers.policy import PRETRAINED_DIR, PRETRAINED_NAME

    if car:
        return tuple(n for n in CLASSIC_NAMES if n != "passive") + tuple(CAR_NAMES)
    shipped = (PRETRAINED_DIR / f"{PRETRAINED_NAME}.safetensors").is_file()
    return tuple(n for n in CLASSIC_NAMES if n != "passive") + (
        (PRETRAINED_NAME,) if shipped else ())
PAPER_COLUMNS = (("mean_abs_v_b", "mean|ẋb|"), ("q3_abs_v_b", "Q3|ẋb|"),
                 ("mean_abs_a_b", "mean|ẍb|"), ("q3_abs_a_b", "Q3|ẍb|"),
                 ("sampled_mean_abs_a_b", "s:mean|ẍ|"), ("sampled_q3_abs_a_b", "s:Q3|ẍ|"))
"""The seed's four metrics (% change vs passive), accelerations in true time, then the two
accelerations seed-sampled ("s:", as the seed's Table II): (metric, column heading)."""
STANDARD_COLUMNS = (("wk_rms_a_b", "Wk a_w", 1.0, "m/s²"), ("vdv", "VDV", 1.0, "m/s^1.75"),
                    ("rms_deflection", "RMS defl", 1000.0, "mm"),
                    ("max_abs_deflection", "max defl", 1000.0, "mm"),
                    ("rms_tyre_load_ratio", "RMS tyre", 1.0, "-"),
                    ("mean_actuator_power", "power", 1.0, "W"))
"""Standard metrics (absolute): (metric, heading, display scale, display unit)."""
CAR_COLUMNS = (("wk_rms_a_seat", "seat a_w", 1.0, "m/s²"),
               ("we_rms_a_pitch", "We pitch", 1.0, "rad/s²"),
               ("we_rms_a_roll", "We roll", 1.0, "rad/s²"),
               ("vibration_total_value", "VTV", 1.0, "m/s²"))
"""Added for a half or full car (the seat, ISO 2631-1 rotational weighting, the point
vibration total value); We roll only for a full car."""


@dataclass(frozen=True)
class Row:
    """One controller on every scenario of a protocol (metrics only, records dropped)."""

    name: str
    """Controller label."""
    kind: str
    """"passive", "classic", "policy" or "oracle" (a road-aware optimum, best found)."""
    metrics: dict[str, dict[str, float]]
    """scenario name → metric → absolute value (`evaluation.metrics.METRICS`)."""
    change: dict[str, dict[str, float]]
    """scenario name → metric → % change vs passive."""
    info: dict = field(default_factory=dict)
    """Extra facts (the oracle's settings, time and cache use per scenario)."""
    corners: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    """A car's per-corner metrics: scenario name → corner → metric → value
    (`evaluation.metrics.CORNER_METRICS`); empty for a quarter car."""


@dataclass(frozen=True)
class Comparison:
    """The rows of a comparison and the scenarios they were measured on."""

    protocol: str
    """Protocol name."""
    k: int
    """Runs per scenario."""
    scenarios: tuple[Scenario, ...]
    """Scenarios, in protocol order."""
    rows: tuple[Row, ...]
    """One row per controller, in the order asked."""
    vehicle: VehicleModel
    """The vehicle."""


def parse_controllers(spec: str, objectives: Sequence[str] = DEFAULT_ORACLE_OBJECTIVES,
                      car: bool = False) -> list[str]:
    """Comma-separated controller list → names; ``oracle`` → one ``oracle:<objective>`` each.

    ``all`` stands for every classic law, ``pretrained`` when it is shipped, and
    ``oracle``; on a car (``car=True``: a half or full car) for every classic law (per
    corner; LQR on the car's model) and modal skyhook. Accepts names of `CONTROLLER_NAMES`,
    policy file paths and ``oracle:<objective>``.
    """
    from ..controllers.policy import PRETRAINED_DIR, PRETRAINED_NAME

    out: list[str] = []
    for token in (t.strip() for t in str(spec).split(",")):
        if not token:
            continue
        if token == "all" and car:
            out += [*CLASSIC_NAMES, *CAR_NAMES]
        elif token == "all":
            shipped = (PRETRAINED_DIR / f"{PRETRAINED_NAME}.safetensors").is_file()
            out += [*CLASSIC_NAMES, *([PRETRAINED_NAME] if shipped else []),
                    *(f"{ORACLE}:{o}" for o in objectives)]
        elif token == ORACLE:
            out += [f"{ORACLE}:{o}" for o in objectives]
        elif token.startswith(f"{ORACLE}:"):
            check_objective(token.split(":", 1)[1])
            out.append(token)
        elif token.lower() in CONTROLLER_NAMES or Path(token).suffix or Path(token).exists():
            out.append(token.lower() if token.lower() in CONTROLLER_NAMES else token)
        else:
            raise InputError(f"--controllers entry {token!r}: must be one of "
                             f"{', '.join(CONTROLLER_NAMES)}, oracle, oracle:OBJECTIVE, all "
                             "or a policy file path")
    require(bool(out), "--controllers", spec, "a non-empty comma-separated list")
    repeated = sorted({n for i, n in enumerate(out) if n in out[:i]})
    require(not repeated, "--controllers", spec,
            f"a list without repeats (repeated: {', '.join(repeated)})")
    return out


def check_objective(objective: str) -> None:
    # The oracle's own check, without importing torch.
    ok = objective in ("v_b", "a_b")
    if objective.startswith("mix:"):
        try:
            ok = 0.0 <= float(objective[4:]) <= 1.0
        except ValueError:
            ok = False
    require(ok, "oracle objective", objective, "v_b, a_b or mix:W with W in [0, 1]")


def _oracle_factory(objective: str, protocol: str, vehicle: VehicleModel, config_kw: dict,
                    cache_dir: Path | None, info: dict, progress: bool,
                    warm_starts: dict | None = None, bar=None):
    """Scenario → ReplayController of the oracle's sequences (torch imported here).

    `warm_starts` (scenario name → controller name → its action sequences) is shared by
    the rows of one comparison: the causal rows evaluated before fill it, so each causal
    controller is simulated once per scenario, not again per objective. `bar`: the
    comparison's bar, advanced by one per scenario optimised (its line written above it)."""
    from ..agents.oracle import OracleConfig, oracle_sequences
    from ..controllers.oracle import ReplayController
    from ..rollout.engine import sample_roads
    from ..rollout.simulate import road_inputs
    from .protocols import run_scenario

    params = vehicle.params
    car = vehicle.n_corners > 1
    config = OracleConfig(objective=objective, **config_kw)
    names = warm_start_names(car)
    info["config"] = asdict(config)
    info["warm_starts"] = list(names)
    info["optimised_column"] = {"v_b": "mean_abs_v_b", "a_b": "mean_abs_a_b"}.get(
        objective, f"{objective} (weighted mean_abs_v_b and mean_abs_a_b)")
    if car:
        info["objective_on_car"] = ("mean |ż| and true-time mean |z̈|: the body's heave at "
                                    "the centre of gravity (agents.oracle.cars)")
    info["scenarios"] = {}

    def build(sc: Scenario) -> Controller:
        if car:
            road = sample_roads(list(sc.roads), [sc.speed] * sc.k, vehicle,
                                sc.dt / sc.substeps, sc.steps * sc.substeps + 1)
        else:
            road = road_inputs(list(sc.roads), sc.speed, sc.dt, sc.steps, sc.substeps)
        t0 = time.perf_counter()
        done = {} if warm_starts is None else warm_starts.setdefault(sc.name, {})
        for n in names:
            if n not in done:
                done[n] = _actions(run_scenario(make_controller(n, params, vehicle), sc,
                                                vehicle), vehicle)
        initial = [done[n] for n in names]
        res, cached = oracle_sequences(road, params, sc.dt, sc.steps, sc.substeps, config,
                                       cache_dir, label=f"{protocol}_{vehicle.name}_{sc.name}"
                                       if car else f"{protocol}_{sc.name}", initial=initial,
                                       vehicle=vehicle if car else None)
        wall = time.perf_counter() - t0
        info["scenarios"][sc.name] = {"seconds": res.seconds, "cached": cached,
                                      "wall_seconds": wall, **_evidence(res)}
        if progress:
            how = "from cache" if cached else f"optimised in {res.seconds:.1f} s"
            line = f"oracle:{objective} on {sc.name}: {sc.k} roads, {how}"
            if bar is None:
                print(line, file=sys.stderr)
            else:
                bar.write(line, file=sys.stderr)
        if bar is not None:
            bar.update(1)
        return ReplayController(res.actions, name=f"{ORACLE}:{objective}")

    return build


def _actions(rec, vehicle: VehicleModel) -> np.ndarray:
    """The normalised actions (K, T, A) a record's settings came from."""
    if vehicle.n_corners == 1:
        return vehicle.action(np.stack([rec.c_a, rec.k_a], axis=-1))
    setting = np.stack([rec.c_a, rec.k_a], axis=-1)          # (K, T, C, 2)
    K, T = setting.shape[:2]
    return vehicle.action(setting.reshape(K * T, -1)).reshape(K, T, -1)


def _evidence(res) -> dict:
    """Optimality evidence of an oracle result: medians and maxima over roads."""
    out = {}
    for field_name in ("start_gap", "projected_gradient"):
        a = getattr(res, field_name, None)
        if a is not None and np.size(a):
            out[f"{field_name}_median"] = float(np.median(a))
            out[f"{field_name}_max"] = float(np.max(a))
    return out


def compare(controllers: Sequence[str | Controller], protocol: str = "paper",
            k: int | None = None, vehicle: VehicleModel | None = None,
            oracle_config: dict | None = None, cache_dir: str | Path | None = None,
            progress: bool = False, preview=None, roads: str | int = "test") -> Comparison:
    """Evaluate each controller (and oracle rows) on the same roads of a protocol.

    Parameters
    ----------
    controllers : sequence of str or Controller
        Names for `make_controller`, policy paths, ``oracle:<objective>``, or
        Controller objects.
    protocol : {"paper", "standard"}
    k : int, optional
        Runs per scenario (the protocol's default if None).
    vehicle : VehicleModel, optional
        The seed's quarter car if None (the classic laws and the oracle are the quarter
        car's and take its parameters).
    oracle_config : dict, optional
        Fields of `agents.oracle.OracleConfig` other than the objective.
    cache_dir : str or Path, optional
        Oracle cache folder (None: no cache).
    progress : bool
        Progress on stderr: one bar over every simulation of the comparison (passive's and
        each row's, a scenario's K roads each) and each oracle scenario's optimisation, so
        that its time left is the comparison's.
    preview : actuation.PreviewModel, optional
        The preview sensor of every controller with a preview observation
        (`controllers.previewed.with_preview`); None: each one's own (error-free by default).
    roads : str or int
        The road set of the random roads (`roads.seeds.road_set_base`).
    """
    from ..controllers.previewed import with_preview
    from .protocols import scenarios
    from .runner import progress_bar

    vehicle = resolve_vehicle(vehicle)
    built = []                           # every row checked before the first simulation
    for spec in controllers:
        if isinstance(spec, str) and spec.startswith(f"{ORACLE}:"):
            if getattr(vehicle, "fmu_map", None) is not None:
                raise InputError("controllers: the oracle rows optimise the project's own "
                                 "equations, not a vehicle FMU; leave them out")
            require(vehicle.n_corners <= 2, "controller", spec,
                    "a causal controller on the full car (the road-aware optimum is the "
                    "quarter and half car's)")
            check_objective(spec.split(":", 1)[1])
            built.append(None)
        else:
            ctrl = make_controller(spec, vehicle=vehicle) if isinstance(spec, str) else spec
            check_fits(with_preview(ctrl, preview), vehicle,
                       DEFAULT_K.get(protocol, 1) if k is None else k)
            built.append(ctrl)
    scs = tuple(scenarios(protocol, k, roads))
    n_oracle = sum(c is None for c in built)
    with progress_bar(len(scs) * (1 + len(built) + n_oracle), progress, "compare") as bar:
        return _compare(controllers, built, protocol, k, vehicle, oracle_config, cache_dir,
                        progress, preview, scs, bar)


def _compare(controllers, built, protocol, k, vehicle, oracle_config, cache_dir, progress,
             preview, scs, bar) -> Comparison:
    """`compare` once every row is checked, advancing its one `bar`."""
    from ..controllers.previewed import note_unused_preview, with_preview
    from .runner import baseline, evaluate

    passive = baseline(protocol, k, vehicle, scenario_list=scs, bar=bar)
    cache = None if cache_dir is None else Path(cache_dir)
    rows = []
    warm_starts: dict = {}
    # The oracle's warm starts: a causal row's sequences when it ran as the oracle would
    # run it (by name, no preview sensor swapped in; deterministic, so the same sequences).
    oracle = any(isinstance(c, str) and c.startswith(f"{ORACLE}:") for c in controllers)
    warm = set(warm_start_names(vehicle.n_corners > 1)) if oracle else set()
    plain: dict = {}
    for spec, ready in zip(controllers, built, strict=True):
        info: dict = {}
        if ready is None:                # an oracle row (checked above)
            objective = spec.split(":", 1)[1]
            kw = dict(oracle_config or {})
            if kw.get("method", "lbfgsb") == "lbfgsb" and kw.get("iterations") is None:
                kw["iterations"] = ORACLE_ITERATIONS.get(protocol)
                if protocol == "standard":
                    kw = {**ORACLE_STANDARD, **kw}
            ctrl = _oracle_factory(objective, protocol, vehicle, kw, cache, info, progress,
                                   warm_starts, bar)
            kind = "oracle"
        else:
            ctrl = ready
            plain[spec] = ctrl
            ctrl = with_preview(ctrl, preview)
            name = getattr(ctrl, "name", str(spec))
            kind = ("passive" if name == "passive" else
                    "classic" if name in (*CLASSIC_NAMES, *PREVIEW_NAMES, *CAR_NAMES)
                    else "policy")
        t0 = time.perf_counter()
        result = evaluate(ctrl, protocol, k, vehicle=vehicle, passive=passive, bar=bar)
        info["evaluate_seconds"] = time.perf_counter() - t0
        if kind != "oracle" and isinstance(spec, str) and spec in warm and ctrl is plain[spec]:
            for r in result.results:                        # the oracle's warm start
                warm_starts.setdefault(r.scenario.name, {})[spec] = _actions(r.record, vehicle)
        rows.append(Row(name=result.controller, kind=kind,
                        metrics={r.scenario.name: dict(r.metrics) for r in result.results},
                        change={r.scenario.name: dict(r.change) for r in result.results},
                        info=info,
                        corners={r.scenario.name: {c: {m: v["controller"] for m, v in ms.items()}
                                                   for c, ms in r.corners.items()}
                                 for r in result.results}))
        del result                                          # records are large; keep metrics
    note_unused_preview(preview, list(plain.values()), "no controller compared")
    return Comparison(protocol, passive.k, passive.scenarios, tuple(rows), vehicle)


def _fmt(v: float, width: int, pct: bool = False) -> str:
    if v is None or not math.isfinite(v):
        return f"{'n/a':>{width}}"
    return f"{v:>+{width}.2f}" if pct else f"{v:>{width}.4g}"


def standard_columns(vehicle: VehicleModel) -> tuple[tuple[str, str, float, str], ...]:
    """The absolute columns of a vehicle's table: `STANDARD_COLUMNS`, and for a car the seat,
    pitch (and roll), vibration total value of `CAR_COLUMNS`."""
    C = getattr(vehicle, "n_corners", 1)
    if C < 2:
        return STANDARD_COLUMNS
    roll = "a_roll" in getattr(vehicle, "output_units", {})
    return STANDARD_COLUMNS + tuple(c for c in CAR_COLUMNS
                                    if roll or c[0] != "we_rms_a_roll")


def format_comparison(comp: Comparison) -> str:
    """One table per scenario: rows controllers, columns the seed's four metrics and the
    standard metrics (for a car also the seat's, the rotational and the vibration total
    value, and a second table of per-corner metrics); oracle rows (road-aware optimum, best
    found) below a rule."""
    w_name = max(12, *(len(r.name) for r in comp.rows)) + 2
    columns = standard_columns(comp.vehicle)
    heads = [h for _, h in PAPER_COLUMNS] + [h for _, h, _, _ in columns]
    units = ["%"] * len(PAPER_COLUMNS) + [u for _, _, _, u in columns]
    w = 10
    car = getattr(comp.vehicle, "n_corners", 1) > 1
    lines = [f"Comparison on protocol {comp.protocol}, K = {comp.k} runs per scenario. "
             "Seed's metrics: % change vs passive on the same roads (negative = reduction), "
             "ẍ_b in true time, s: = seed-sampled (as the seed's Table II); standard metrics: "
             "absolute values, in true time."
             + (" Car: ẋ_b, ẍ_b, Wk a_w and VDV are the body's heave at the centre of "
                "gravity; deflection and tyre load pooled over the corners (each per corner "
                "below)." if car else "")]
    for sc in comp.scenarios:
        lines += ["", f"{sc.label} ({sc.name}): {sc.speed:g} m/s, {sc.steps} steps of "
                  f"{sc.dt:g} s, {sc.substeps} road sample(s) per step",
                  f"{'controller':<{w_name}}" + "".join(f"{h:>{w}}" for h in heads),
                  f"{'':<{w_name}}" + "".join(f"{'[' + u + ']':>{w}}" for u in units)]
        limit_rule = False
        for row in comp.rows:
            if row.kind == "oracle" and not limit_rule:
                lines.append("-" * (w_name + w * len(heads)) + f"  {ORACLE_LABEL}:")
                limit_rule = True
            cells = [_fmt(row.change[sc.name][m], w, pct=True) for m, _ in PAPER_COLUMNS]
            cells += [_fmt(row.metrics[sc.name][m] * s, w) for m, _, s, _ in columns]
            lines.append(f"{row.name:<{w_name}}" + "".join(cells))
        with_corners = [r for r in comp.rows if r.corners.get(sc.name)]
        if with_corners:
            lines += ["", f"  per corner, {sc.name}:"]
            lines += format_corner_table([r.name for r in with_corners],
                                         [r.corners[sc.name] for r in with_corners], w_name)
    oracle_rows = [r for r in comp.rows if r.kind == "oracle"]
    if oracle_rows:
        cfg = oracle_rows[0].info.get("config", {})
        warm = ", ".join(oracle_rows[0].info.get("warm_starts", ()))
        how = ("box-bounded L-BFGS-B with the exact adjoint, continuation over smoothing "
               f"{tuple(cfg.get('smoothing', ()))}, up to {cfg.get('iterations') or 150} "
               f"iterations per stage, run from passive and the best "
               f"{(cfg.get('optimized_starts') or 2) - 1} warm start(s), all others kept as "
               "candidates" if cfg.get("method") == "lbfgsb" else
               f"Adam on tanh-bounded settings, {cfg.get('iterations') or 500} iterations, "
               f"{cfg.get('restarts')} restarts from passive and noise")
        lines += ["", f"{ORACLE_LABEL[0].upper()}{ORACLE_LABEL[1:]}: each road's (k_a, c_a) "
                  f"sequence optimised with the road known ({how}; warm starts: {warm}), "
                  "replayed in the numpy simulator. A local optimum, not a limit; each row "
                  "is optimal only for its own column (oracle:v_b → mean|ẋb|, oracle:a_b → "
                  "true-time mean|ẍb|). Per scenario: optimisation time [s]; spread of the "
                  "optimised starts' results, median/max over roads [relative]; projected-"
                  "gradient ∞-norm, median/max [per unit of the scaled setting]:"]
        for r in oracle_rows:
            lines.append(f"  {r.name}:")
            for n, v in r.info.get("scenarios", {}).items():
                ev = ""
                if "start_gap_median" in v:
                    ev = (f"; gap {v['start_gap_median']:.1e}/{v['start_gap_max']:.1e}; "
                          f"|pg| {v['projected_gradient_median']:.1e}/"
                          f"{v['projected_gradient_max']:.1e}")
                lines.append(f"    {n}: {v['seconds']:.1f} s"
                             f"{' (cached)' if v['cached'] else ''}{ev}")
    return "\n".join(lines)


def comparison_json(comp: Comparison, command: str | None = None) -> dict:
    """The comparison as a JSON-ready dict (NaN → null); `command` is the command line that
    produced it (`common.provenance.command_line`), None when called from Python. A car's
    rows carry their per-corner metrics (``corners``), as the console's second table."""
    from .report import _clean

    doc = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "suspensionlab_version": __version__,
        "command": command,
        "protocol": comp.protocol,
        "road_set": comp.scenarios[0].road_set,
        "k": comp.k,
        "vehicle": comp.vehicle.name,
        "params": asdict(comp.vehicle.params),
        **fmu_fields(comp.vehicle),
        "controllers": [{"name": r.name, "kind": r.kind, "info": r.info} for r in comp.rows],
        "definitions": {
            "change_pct": "100·(controller − passive)/passive on the same roads [%]",
            "metrics": {m: {"unit": u, "definition": d} for m, (u, d) in METRICS.items()},
            "oracle": f"{ORACLE_LABEL}: per-road (k_a, c_a) sequence optimised with the road "
                      "known in advance by a local optimiser (not a controller, and not a "
                      "limit: the best found, optimal only for the column it optimised), "
                      "replayed in the numpy simulator",
        },
        "scenarios": {
            sc.name: {
                "label": sc.label, "speed": sc.speed, "dt": sc.dt, "steps": sc.steps,
                "substeps": sc.substeps, "k": sc.k,
                "seeds": None if sc.seeds is None else list(sc.seeds),
                "rows": {r.name: {"metrics": r.metrics[sc.name],
                                  "change_pct": r.change[sc.name],
                                  **({"corners": r.corners[sc.name]}
                                     if r.corners.get(sc.name) else {})}
                         for r in comp.rows},
            } for sc in comp.scenarios},
    }
    return _clean(doc)


def tradeoff_figure(comp: Comparison, path: str | Path,
                    scenario_names: Sequence[str] | None = None) -> Path:
    """Wk-RMS a_w against RMS deflection and against RMS tyre load, a point per controller.

    One row of two panels per scenario (`DEFAULT_FIGURE_SCENARIOS` if None).
    """
    from .plots import tradeoff_figure as draw

    known = [sc.name for sc in comp.scenarios]
    names = [n for n in (scenario_names or DEFAULT_FIGURE_SCENARIOS.get(comp.protocol, ()))
             if n in known] or known[:3]
    return draw(comp, path, names)
