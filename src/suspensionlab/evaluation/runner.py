"""`evaluate`: one controller (or many) against passive on every scenario of a protocol.

The passive baseline of a protocol is simulated once per call (`baseline`)
and can be passed in again, so a comparison of many controllers simulates
passive once: ``evaluate_many`` does exactly that.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import dataclass, field

import numpy as np

from ..common.numbers import percent_change
from ..common.validation import InputError
from ..controllers.base import Controller, Passive
from ..rollout.protocols import check_fits
from ..rollout.simulate import SimulationRecord
from ..vehicle.model import VehicleModel
from ..vehicle.registry import resolve_vehicle
from .metrics import changes, corner_metrics, metrics, settling_times
from .protocols import Scenario, run_scenarios, scenarios


@dataclass(frozen=True, eq=False)
class Baseline:
    """The passive suspension on every scenario of a protocol."""

    protocol: str
    """Protocol name."""
    scenarios: tuple[Scenario, ...]
    """The scenarios, in order."""
    records: tuple[SimulationRecord, ...]
    """Passive record of each scenario."""
    metrics: tuple[dict[str, float], ...]
    """Passive metrics of each scenario (`metrics.metrics`)."""
    settling: tuple[np.ndarray, ...]
    """Passive settling times [s] of each scenario, shape (K, n_humps)."""
    vehicle: VehicleModel
    """The vehicle it was simulated with."""

    @property
    def k(self) -> int:
        """Runs per scenario."""
        return self.scenarios[0].k


@dataclass(frozen=True, eq=False)
class ScenarioResult:
    """A controller and passive on one scenario's roads."""

    scenario: Scenario
    """The scenario."""
    record: SimulationRecord
    """The controller's record."""
    passive_record: SimulationRecord
    """Passive's record on the same roads."""
    metrics: dict[str, float]
    """The controller's absolute metrics (`metrics.METRICS`)."""
    passive_metrics: dict[str, float]
    """Passive's absolute metrics."""
    change: dict[str, float]
    """% change of each metric vs passive (negative = reduction; NaN if passive is 0)."""
    settling: np.ndarray
    """The controller's settling time [s] after each hump, shape (K, n_humps), NaN = unsettled."""
    passive_settling: np.ndarray
    """Passive's settling times [s], same shape."""
    corners: dict = field(default_factory=dict)
    """A car's per-corner metrics {corner: {metric: {"controller", "passive", "change_pct"}}}
    (`metrics.corner_metrics`); empty for a quarter car."""


@dataclass(frozen=True, eq=False)
class EvaluationResult:
    """Everything `evaluate` measured, scenario by scenario."""

    controller: str
    """Controller name."""
    protocol: str
    """Protocol name."""
    k: int
    """Runs per scenario."""
    results: tuple[ScenarioResult, ...]
    """Per-scenario results, in protocol order."""
    vehicle: VehicleModel
    """The vehicle."""

    def __getitem__(self, name: str) -> ScenarioResult:
        for r in self.results:
            if r.scenario.name == name:
                return r
        raise KeyError(f"scenario {name!r}: not in {[r.scenario.name for r in self.results]}")

    @property
    def names(self) -> list[str]:
        """Scenario names, in order."""
        return [r.scenario.name for r in self.results]


def _corners(record: SimulationRecord, passive: SimulationRecord, vehicle) -> dict:
    """Per-corner metrics of the controller and passive, with the % change."""
    ours, ref = corner_metrics(record, vehicle), corner_metrics(passive, vehicle)
    return {c: {m: {"controller": v, "passive": ref[c][m],
                    "change_pct": percent_change(v, ref[c][m])} for m, v in vals.items()}
            for c, vals in ours.items()}


def progress_bar(total: int, progress: bool, desc: str = "evaluate"):
    """A progress bar on stderr over `total` simulations (one scenario's K roads each);
    cleared when closed."""
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, file=sys.stderr, disable=not progress,
                leave=False, unit="sim")


def _scenario_rng(seed: int | None, index: int) -> np.random.Generator | None:
    return None if seed is None else np.random.default_rng((seed, index))


def baseline(protocol: str = "paper", k: int | None = None, vehicle: VehicleModel | None = None,
             progress: bool = False, scenario_list: Sequence[Scenario] | None = None,
             *, bar=None, roads: str | int = "test") -> Baseline:
    """Simulate passive on every scenario of `protocol` on road set `roads` (or of
    `scenario_list`).

    `bar` is an open tqdm bar to advance instead of a new one (used by `evaluate`).
    """
    vehicle = resolve_vehicle(vehicle)
    scs = tuple(scenarios(protocol, k, roads) if scenario_list is None else scenario_list)
    with progress_bar(len(scs), progress) if bar is None else nullcontext(bar) as bar:
        records = run_scenarios([(Passive(vehicle.n_actuators), sc, None) for sc in scs],
                                vehicle, _advance(bar))
    return _baseline_of(protocol, scs, records, vehicle)


def _advance(bar) -> Callable[[int, str], None]:
    """`run_scenarios`' ``done``: advance `bar` by the jobs finished, naming the last."""
    def done(n: int, label: str) -> None:
        bar.set_postfix_str(label if len(label) <= 60 else label[:57] + "...")
        bar.update(n)
    return done


def _baseline_of(protocol: str, scs: Sequence[Scenario], records: Sequence[SimulationRecord],
                 vehicle: VehicleModel) -> Baseline:
    """The `Baseline` of passive's records on scenarios `scs`."""
    return Baseline(protocol, tuple(scs), tuple(records),
                    tuple(metrics(rec, vehicle) for rec in records),
                    tuple(settling_times(rec, sc.humps)
                          for rec, sc in zip(records, scs, strict=True)), vehicle)


def evaluate(controller: Controller | Callable[[Scenario], Controller], protocol: str = "paper",
             k: int | None = None, progress: bool = False, vehicle: VehicleModel | None = None,
             passive: Baseline | None = None, seed: int | None = 0,
             roads: str | int = "test", *, bar=None) -> EvaluationResult:
    """Evaluate a controller against passive on every scenario of a protocol.

    Parameters
    ----------
    controller : Controller, or a callable Scenario → Controller
        A callable builds one controller per scenario (e.g. the oracle's
        `ReplayController` of per-road action sequences, which knows the
        scenario's roads); the result is named after the first one.
    protocol : {"paper", "standard"}
        See `suspensionlab.evaluation.protocols`.
    k : int, optional
        Runs per scenario (default 50 for "paper", 20 for "standard").
    progress : bool
        Show a tqdm progress bar on stderr.
    vehicle : VehicleModel, optional
        The seed's quarter car if None.
    passive : Baseline, optional
        A passive baseline of the same protocol and K to reuse (from `baseline`);
        simulated here if omitted.
    seed : int or None
        Scenario i resets the controller with ``default_rng((seed, i))`` (for
        stochastic controllers; deterministic ones ignore it).
    roads : str or int
        The road set of the random roads (`roads.seeds.road_set_base`: "test", the
        held-out "fresh-1" … "fresh-4", or a seed base); a given `passive` brings its own.
    bar : tqdm, optional
        An open bar to advance instead of a new one (`compare`: one bar over all its
        simulations), by one per simulation (a scenario's K roads).
    """
    per_scenario = callable(controller) and not hasattr(controller, "act")
    name = None if per_scenario else getattr(controller, "name", type(controller).__name__)
    vehicle = resolve_vehicle(vehicle)
    if passive is not None and (passive.protocol != protocol or passive.vehicle != vehicle
                                or (k is not None and passive.k != k)):
        raise InputError(f"passive baseline is for protocol {passive.protocol!r}, K = "
                         f"{passive.k} (and its own vehicle): must match protocol "
                         f"{protocol!r}, K = {k} and vehicle")
    scs = passive.scenarios if passive is not None else tuple(scenarios(protocol, k, roads))
    ctrls = [controller(sc) if per_scenario else controller for sc in scs]
    for ctrl, sc in zip(ctrls, scs, strict=True):   # refused before the first simulation
        if per_scenario or sc is scs[0]:
            check_fits(ctrl, vehicle, sc.k)
    name = name or getattr(ctrls[0], "name", type(ctrls[0]).__name__)
    jobs = [(ctrl, sc, _scenario_rng(seed, i))
            for i, (ctrl, sc) in enumerate(zip(ctrls, scs, strict=True))]
    if passive is None:          # passive's jobs too: all of them may share one batch
        jobs = [(Passive(vehicle.n_actuators), sc, None) for sc in scs] + jobs
    with progress_bar(len(jobs), progress) if bar is None else nullcontext(bar) as bar:
        records = run_scenarios(jobs, vehicle, _advance(bar))
    if passive is None:
        passive = _baseline_of(protocol, scs, records[:len(scs)], vehicle)
        records = records[len(scs):]
    out = []
    for i, (sc, rec) in enumerate(zip(scs, records, strict=True)):
        values = metrics(rec, vehicle)
        out.append(ScenarioResult(
            scenario=sc, record=rec, passive_record=passive.records[i], metrics=values,
            passive_metrics=passive.metrics[i], change=changes(values, passive.metrics[i]),
            settling=settling_times(rec, sc.humps), passive_settling=passive.settling[i],
            corners=_corners(rec, passive.records[i], vehicle)))
    return EvaluationResult(name, protocol, passive.k, tuple(out), vehicle)


def evaluate_many(controllers: Sequence[Controller], protocol: str = "paper",
                  k: int | None = None, progress: bool = False,
                  vehicle: VehicleModel | None = None, seed: int | None = 0,
                  roads: str | int = "test") -> list[EvaluationResult]:
    """`evaluate` each controller on the same roads, with passive simulated once."""
    passive = baseline(protocol, k, vehicle, progress, roads=roads)
    return [evaluate(c, protocol, k, progress, vehicle, passive, seed) for c in controllers]


PAPER_ISO_E_PROTOCOL = ("paper protocol, scenario iso_E: paper_iso_road('E', default_rng(s)) for "
                        "s in roads.seeds.evaluation_seeds(K), 1000 steps of 0.01 s at 1 m/s, "
                        "the controller vs Passive on the same roads, pooled means; "
                        "acceleration in true time (acceleration_sampled_pct: the seed's "
                        "sample)")
"""How `paper_iso_e` measures (written next to the numbers it returns)."""


def paper_iso_e(controller: Controller, k: int = 50, vehicle: VehicleModel | None = None
                ) -> dict:
    """The quick check of a shipped policy: the seed's ISO E column (mean |ẋ_b|, mean |ẍ_b|).

    `evaluate` on the paper protocol's ``iso_E`` scenario alone (K held-out roads).
    Returns {"roads", "velocity_pct", "acceleration_pct" (true time),
    "acceleration_sampled_pct" (seed-sampled, like for like with the seed's −17.22 %),
    "mean_abs_v_b", "mean_abs_a_b", "passive_mean_abs_v_b", "passive_mean_abs_a_b",
    "protocol"}.
    """
    iso = [sc for sc in scenarios("paper", k) if sc.name == "iso_E"]
    passive = baseline("paper", k, vehicle, scenario_list=iso)
    r = evaluate(controller, "paper", k, vehicle=vehicle, passive=passive)["iso_E"]
    return {"roads": k, "velocity_pct": r.change["mean_abs_v_b"],
            "acceleration_pct": r.change["mean_abs_a_b"],
            "acceleration_sampled_pct": r.change["sampled_mean_abs_a_b"],
            "mean_abs_v_b": r.metrics["mean_abs_v_b"], "mean_abs_a_b": r.metrics["mean_abs_a_b"],
            "passive_mean_abs_v_b": r.passive_metrics["mean_abs_v_b"],
            "passive_mean_abs_a_b": r.passive_metrics["mean_abs_a_b"],
            "protocol": PAPER_ISO_E_PROTOCOL}


TABLE_II_CELLS = ("mean_abs_v_b", "q3_abs_v_b", "mean_abs_a_b", "q3_abs_a_b",
                  "sampled_mean_abs_a_b", "sampled_q3_abs_a_b")
"""The seed's Table II metrics, accelerations true time and seed-sampled (`metrics`)."""


def paper_table(controller: Controller, k: int = 50, vehicle: VehicleModel | None = None
                ) -> dict:
    """The seed's Table II cells of a controller: the % change vs passive of every
    `TABLE_II_CELLS` metric on each paper scenario (K runs each), and K.

    Returns {"roads": K, "protocol": "paper", "scenarios": {scenario: {metric: % change}}}.
    """
    res = evaluate(controller, "paper", k, vehicle=vehicle)
    return {"roads": k, "protocol": "paper",
            "scenarios": {r.scenario.name: {m: float(r.change[m]) for m in TABLE_II_CELLS}
                          for r in res.results}}
