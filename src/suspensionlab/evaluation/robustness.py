"""The robustness protocol: a controller on an imperfect car, one factor at a time.

A controller designed (or trained) for the nominal car is driven, unchanged, over a
fixed seeded road set (`protocols.robustness_scenarios`: the paper's ``iso_E`` and the
standard protocol's ``iso_C@20``, K roads each) in each condition of a grid. Every
condition changes ONE factor from nominal:

==============  ==========================  =============================================
factor          levels                      what changes
==============  ==========================  =============================================
``delay``       10, 20, 40 ms               the setting is realised that late (transport
                                            delay of whole control steps, `actuation`)
``lag``         5, 20 ms                    first-order lag τ of the realised setting
``noise``       1, 3 %                      Gaussian noise on every measured observation
                                            column, σ = that fraction of the column's RMS
                                            under passive on the scenario's roads, seeded
``mass``        −20, +30 %                  sprung mass (m_b; a car's m_s with its
                                            pitch and roll inertias, as the payload of
                                            `vehicle.spread`), the plant only: the
                                            controller keeps its nominal design
``nonlinear``   on                          unilateral tyre and bump stops 8 cm either
                                            side (``params.nonlinear`` =
                                            ``STOPS_AND_LIFT_OFF``) on every corner
==============  ==========================  =============================================

plus ``nominal`` and one ``combined`` condition with every factor at its largest level
(40 ms, 20 ms, 3 %, +30 %, nonlinear on), reported but left out of the worst case, which is over the
one-factor grid. The grid is the same on every vehicle (``--vehicle quarter|half|full``);
sensor noise is per observed channel (each corner's), scaled by that channel's own RMS;
the vehicle's actuator (the seed's (c_a, k_a) or the force actuator) is kept. A preview
controller reads the road through its own preview sensor (``--preview-*``,
`controllers.with_preview`) in every condition. In each condition passive is driven on
the same car (its settings are 0, so actuator and sensor errors do not change it; it is
simulated once per distinct car).
Per scenario, condition and metric we report the controller's value, passive's, the
change against passive in the same condition and the change against the controller's
own nominal value; per metric the worst condition: the largest change against passive
(every metric here is "lower is better").
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Sequence
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np

from ..actuation import ActuatorModel, SensorModel
from ..common.numbers import percent_change
from ..common.validation import InputError, require
from ..controllers.base import Controller, Passive
from ..rollout import observations
from ..rollout.simulate import observation_rms
from ..vehicle.model import VehicleModel
from ..vehicle.registry import resolve_vehicle
from ..vehicle.spread import spread_fields
from .metrics import metrics
from .protocols import DEFAULT_K, Scenario, robustness_scenarios, run_scenario

DELAYS_MS = (10.0, 20.0, 40.0)
"""Actuator transport delays of the grid [ms]."""
LAGS_MS = (5.0, 20.0)
"""Actuator lag time constants of the grid [ms]."""
NOISE_PCT = (1.0, 3.0)
"""Sensor noise levels of the grid [% of each channel's passive RMS]."""
MASS_PCT = (-20.0, 30.0)
"""Sprung-mass changes of the grid [%]."""
METRIC_KEYS = ("mean_abs_v_b", "mean_abs_a_b", "wk_rms_a_b", "rms_deflection",
               "rms_tyre_load_ratio")
"""Metrics of the robustness tables (all "lower is better"); the JSON has every metric."""
SENSOR_SEED = 8_608_000
"""Sensor noise of scenario i is drawn from ``default_rng(SENSOR_SEED + i)``."""


@dataclass(frozen=True)
class Condition:
    """One cell of the grid: the nominal car with (at most) one factor changed."""

    name: str
    """Key in tables and JSON, e.g. "delay_20ms", "noise_3pct", "mass_+30pct"."""
    factor: str
    """"nominal", "delay", "lag", "noise", "mass", "nonlinear" or "combined"."""
    value: float
    """Level of the factor in `unit` (0 for nominal, 1 for nonlinear on)."""
    unit: str
    """"ms", "%" or "-"."""
    delay_s: float = 0.0
    """Actuator transport delay [s] (a whole number of control steps)."""
    lag_s: float = 0.0
    """Actuator lag time constant [s]."""
    noise_fraction: float = 0.0
    """Sensor noise σ / passive RMS of each measured column [-]."""
    mass_change: float = 0.0
    """Relative change of the sprung mass [-]."""
    nonlinear: bool = False
    """Unilateral tyre and bump stops on."""

    @property
    def combined(self) -> bool:
        """True for a condition that changes several factors (not in the worst case)."""
        return self.factor == "combined"

    def actuator(self, dt: float) -> ActuatorModel | None:
        """The actuator model of this condition at control step `dt` [s]; None if ideal."""
        steps = round(self.delay_s / dt)
        require(math.isclose(steps * dt, self.delay_s, rel_tol=0, abs_tol=1e-12),
                "robustness delay", f"{self.delay_s * 1e3:g} ms",
                f"a whole number of control steps of {dt:g} s")
        spec = ActuatorModel(lag=self.lag_s, delay=int(steps))
        return None if spec.ideal else spec

    def vehicle(self, nominal: VehicleModel) -> VehicleModel:
        """The plant of this condition: `nominal` with its sprung mass (and nonlinear
        terms) changed."""
        params = nominal.params
        changes = {}
        if self.mass_change:                 # the payload's fields: m_b; m_s, I_y (, I_x)
            for name in spread_fields(params)[0]:
                changes[name] = getattr(params, name) * (1.0 + self.mass_change)
        if self.nonlinear:
            changes["nonlinear"] = nonlinear_spec(params)
        if not changes:
            return nominal
        # The same model (its actuator kept: force_max) on the changed parameters.
        return dataclasses.replace(nominal, params=dataclasses.replace(params, **changes))


def nonlinear_spec(params):
    """The ``nonlinear`` condition's terms for `params`: the unilateral tyre and bump stops
    8 cm either side of the static position (`vehicle.nonlinear.STOPS_AND_LIFT_OFF`)."""
    from ..vehicle.nonlinear import STOPS_AND_LIFT_OFF

    return STOPS_AND_LIFT_OFF


def has_nonlinear(vehicle: VehicleModel) -> bool:
    """True if the vehicle's parameters can switch on the nonlinear terms."""
    return any(f.name == "nonlinear" for f in dataclasses.fields(vehicle.params))


def conditions(vehicle: VehicleModel | None = None, combined: bool = True) -> list[Condition]:
    """The grid for `vehicle` (the quarter car if None): nominal, each factor alone, and
    (`combined`) every factor at its largest level."""
    vehicle = resolve_vehicle(vehicle)
    out = [Condition("nominal", "nominal", 0.0, "-")]
    out += [Condition(f"delay_{v:g}ms", "delay", v, "ms", delay_s=v / 1e3) for v in DELAYS_MS]
    out += [Condition(f"lag_{v:g}ms", "lag", v, "ms", lag_s=v / 1e3) for v in LAGS_MS]
    out += [Condition(f"noise_{v:g}pct", "noise", v, "%", noise_fraction=v / 100)
            for v in NOISE_PCT]
    out += [Condition(f"mass_{v:+g}pct", "mass", v, "%", mass_change=v / 100)
            for v in MASS_PCT]
    nonlinear = has_nonlinear(vehicle)
    if nonlinear:
        out.append(Condition("nonlinear", "nonlinear", 1.0, "-", nonlinear=True))
    if combined:
        out.append(Condition("combined", "combined", 1.0, "-", delay_s=max(DELAYS_MS) / 1e3,
                             lag_s=max(LAGS_MS) / 1e3, noise_fraction=max(NOISE_PCT) / 100,
                             mass_change=max(MASS_PCT) / 100, nonlinear=nonlinear))
    return out


@dataclass(frozen=True, eq=False)
class RobustnessResult:
    """A controller over the grid: metrics per scenario and condition, with passive's."""

    controller: str
    """Controller name."""
    k: int
    """Roads per scenario."""
    scenarios: tuple[Scenario, ...]
    """The road set."""
    conditions: tuple[Condition, ...]
    """The grid, nominal first."""
    values: dict[str, dict[str, dict[str, float]]]
    """scenario → condition → metric → the controller's value (`metrics.METRICS`)."""
    passive: dict[str, dict[str, dict[str, float]]]
    """scenario → condition → metric → passive's value on the same car."""
    rms: dict[str, list[float]]
    """scenario → passive RMS of each measured observation column (the noise scale)."""
    vehicle: VehicleModel
    """The nominal vehicle."""

    def change(self, scenario: str, condition: str, metric: str) -> float:
        """% change of `metric` against passive in the same condition."""
        return percent_change(self.values[scenario][condition][metric],
                              self.passive[scenario][condition][metric])

    def change_vs_nominal(self, scenario: str, condition: str, metric: str) -> float:
        """% change of the controller's `metric` against its own nominal value."""
        return percent_change(self.values[scenario][condition][metric],
                              self.values[scenario]["nominal"][metric])

    def worst(self, scenario: str, metric: str) -> tuple[str, float]:
        """(condition, % change vs passive) of the worst one-factor condition for `metric`:
        the largest change against passive (NaN changes skipped; nominal if all are)."""
        best_name, best = "nominal", self.change(scenario, "nominal", metric)
        for c in self.conditions:
            v = self.change(scenario, c.name, metric)
            if c.combined or not math.isfinite(v):
                continue
            if not math.isfinite(best) or v > best:
                best_name, best = c.name, v
        return best_name, best


class Cache:
    """Passive's metrics per (scenario, car) and the observation RMS per (scenario,
    observation set), shared by the controllers of a comparison."""

    def __init__(self) -> None:
        self.passive: dict[tuple, dict[str, float]] = {}
        self.rms: dict[tuple, np.ndarray] = {}


def _measured(observation: str, vehicle: VehicleModel) -> int:
    blocks = observations.layout(observation, vehicle.n_states, vehicle.n_corners)
    return blocks["preview"].start if "preview" in blocks else max(
        b.stop for b in blocks.values())


def _rms(sc: Scenario, vehicle: VehicleModel, observation: str, cache: Cache) -> np.ndarray:
    key = (sc.name, sc.k, observation)
    if key not in cache.rms:
        rms = observation_rms(vehicle, list(sc.roads), observation, sc.dt, sc.steps,
                              sc.speed, sc.substeps)
        cache.rms[key] = rms[:_measured(observation, vehicle)]
    return cache.rms[key]


def _passive(sc: Scenario, cond: Condition, car: VehicleModel, cache: Cache
             ) -> dict[str, float]:
    key = (sc.name, sc.k, cond.mass_change, cond.nonlinear)
    if key not in cache.passive:
        rec = run_scenario(Passive(car.n_actuators), sc, car)
        cache.passive[key] = metrics(rec, car)
    return cache.passive[key]


def _nominal(vehicle: VehicleModel | None) -> VehicleModel:
    """The nominal car (the seed's quarter car if None); a vehicle FMU is refused."""
    vehicle = resolve_vehicle(vehicle)
    if getattr(vehicle, "fmu_map", None) is not None:
        raise InputError("--protocol robustness: its grid changes the project's own model's "
                         "parameters, not a vehicle FMU's")
    return vehicle


def evaluate_robustness_many(controllers: Sequence[Controller], k: int | None = None,
                             vehicle: VehicleModel | None = None, seed: int | None = 0,
                             progress: bool = False, roads: str | int = "test"
                             ) -> list[RobustnessResult]:
    """`evaluate_robustness` of each controller on the same roads and grid, passive's runs
    shared (one `Cache`), under one progress bar over all their simulations (its time left
    is the comparison's)."""
    from tqdm import tqdm

    vehicle = _nominal(vehicle)
    k = DEFAULT_K["robustness"] if k is None else k
    scs, conds = tuple(robustness_scenarios(k, roads)), tuple(conditions(vehicle))
    cache = Cache()
    with tqdm(total=len(controllers) * len(scs) * len(conds), desc="robustness",
              file=sys.stderr, disable=not progress, leave=False, unit="sim") as bar:
        return [evaluate_robustness(c, k, vehicle, seed, cache=cache, scenario_list=scs,
                                    condition_list=conds, bar=bar) for c in controllers]


def evaluate_robustness(controller: Controller, k: int | None = None,
                        vehicle: VehicleModel | None = None, seed: int | None = 0,
                        progress: bool = False, cache: Cache | None = None,
                        scenario_list: Sequence[Scenario] | None = None,
                        condition_list: Sequence[Condition] | None = None,
                        roads: str | int = "test", *, bar=None) -> RobustnessResult:
    """Drive `controller` over every condition of the grid on the robustness road set.

    Parameters
    ----------
    controller : Controller
        Built for the nominal `vehicle`; used unchanged in every condition.
    k : int, optional
        Roads per scenario (default `DEFAULT_K["robustness"]`).
    vehicle : VehicleModel, optional
        The nominal car (the seed's quarter car if None).
    seed : int or None
        Condition j of scenario i resets the controller with ``default_rng((seed, i, j))``.
    progress : bool
        A tqdm bar on stderr.
    cache : Cache, optional
        Passive runs and RMS to reuse (a comparison passes one for all controllers).
    scenario_list, condition_list : optional
        Other scenarios or another grid (the tests' small ones); the default ones if None.
    roads : str or int
        The road set of the default scenarios (`roads.seeds.road_set_base`).
    bar : tqdm, optional
        An open bar to advance instead of a new one (`evaluate_robustness_many`).
    """
    from tqdm import tqdm

    vehicle = _nominal(vehicle)
    k = DEFAULT_K["robustness"] if k is None else k
    scs = tuple(robustness_scenarios(k, roads) if scenario_list is None else scenario_list)
    conds = tuple(conditions(vehicle) if condition_list is None else condition_list)
    require(bool(conds) and conds[0].name == "nominal", "conditions",
            [c.name for c in conds], "a grid that starts with the nominal condition")
    cache = Cache() if cache is None else cache
    name = getattr(controller, "name", type(controller).__name__)
    observation = getattr(controller, "observation", "paper")
    values: dict = {}
    passive: dict = {}
    rms: dict = {}
    own = bar is None
    with (tqdm(total=len(scs) * len(conds), desc=f"robustness {name}", file=sys.stderr,
               disable=not progress, leave=False, unit="sim") if own else nullcontext(bar)
          ) as bar:
        for i, sc in enumerate(scs):
            scale = _rms(sc, vehicle, observation, cache)
            rms[sc.name] = [float(v) for v in scale]
            values[sc.name], passive[sc.name] = {}, {}
            for j, cond in enumerate(conds):
                bar.set_postfix_str(f"{sc.name} {cond.name}" if own else
                                    f"{name} on {sc.name} {cond.name}")
                car = cond.vehicle(vehicle)
                sensors = None
                if cond.noise_fraction:
                    sensors = SensorModel.relative(cond.noise_fraction, scale,
                                                   seed=SENSOR_SEED + i)
                rng = None if seed is None else np.random.default_rng((seed, i, j))
                rec = run_scenario(controller, sc, car, rng, cond.actuator(sc.dt), sensors)
                values[sc.name][cond.name] = metrics(rec, car)
                passive[sc.name][cond.name] = _passive(sc, cond, car, cache)
                bar.update()
    return RobustnessResult(name, scs[0].k, scs, conds, values, passive, rms, vehicle)
