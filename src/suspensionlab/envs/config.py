"""Configuration of the environments (any vehicle): one frozen dataclass and its presets."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

from ..actuation import ActuatorModel
from ..actuation.model import validate as validate_actuator
from ..actuation.preview import PreviewModel
from ..actuation.preview import validate as validate_preview
from ..actuation.sensors import SensorModel, check_width
from ..actuation.sensors import validate as validate_sensors
from ..common.validation import InputError, require, require_positive
from ..roads.paper import PAPER_DT, PAPER_SPEED, PAPER_STEPS
from ..rollout import observations
from ..rollout.rewards import RewardConfig
from ..vehicle.full_car import COMMONROAD as FULL_CAR
from ..vehicle.half_car import COMMONROAD as HALF_CAR
from ..vehicle.model import VehicleModel
from ..vehicle.params import PAPER, QuarterCarParams
from ..vehicle.registry import MODELS, is_vehicle_params, model_for
from ..vehicle.spread import ParameterSpread, spread_from_spec


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an environment (of any vehicle); the defaults are the ISO env.

    ``roads`` and ``reward`` also accept a single string (``roads="iso:C"``,
    ``reward="comfort"``); they are normalized to a tuple and a `RewardConfig`.
    """

    params: QuarterCarParams = field(default_factory=lambda: PAPER)
    """Vehicle parameters; their type picks the vehicle (`vehicle.registry`). The seed's
    Table I quarter car by default."""
    roads: tuple[str, ...] = ("iso:B", "iso:C", "iso:D")
    """Road specs (`suspensionlab.roads.road_from_spec`), one drawn uniformly per episode."""
    speed: float | tuple[float, float] = 20.0
    """Vehicle speed [m/s], or a (min, max) range drawn uniformly per episode."""
    dt: float = PAPER_DT
    """Control step [s]."""
    max_steps: int = PAPER_STEPS
    """Control steps per episode; the episode is truncated after the last one."""
    substeps: int = 10
    """Road samples per control step fed to the integrator (1 = the seed's hold) [-]."""
    observation: str = "paper"
    """Observation set (`suspensionlab.rollout.observations`): paper, state, extended, preview:N."""
    reward: RewardConfig = field(default_factory=RewardConfig)
    """Reward function and its weights."""
    stroke: float | None = 0.15
    """Suspension stroke [m]: |x_b − x_w| beyond it terminates the episode; None = no limit."""
    actuator_lag: float = 0.0
    """Actuator first-order lag time constant τ [s]; 0 = the seed's instant actuator."""
    actuator_delay: int = 0
    """Actuator transport delay [control steps]; 0 = none."""
    actuator_rate: float | None = None
    """Actuator rate limit [full setting ranges/s] on each setting column; None = none."""
    actuator_semi_active: tuple[float, float] | None = None
    """Semi-active damper (c_min, c_max) [N·s/m] instead of the seed's actuator: c_a clipped
    to it, k_a = 0; None = the seed's (k_a, c_a)."""
    preview_basis: str = "time"
    """Where a ``preview:N`` observation's samples are (`actuation.preview`): "time" (j·
    preview_spacing seconds ahead) or "distance" (j·preview_spacing metres ahead)."""
    preview_spacing: float | None = None
    """Preview sample spacing [s] (time) or [m] (distance); None = one control step."""
    preview_noise: float = 0.0
    """Standard deviation of the preview's Gaussian error per sample and step [m]."""
    preview_bias: float = 0.0
    """Constant error of every preview sample [m]."""
    preview_range: float | None = None
    """Farthest distance the preview sees [m]; None = unlimited."""
    preview_beyond: str = "zero"
    """A preview sample beyond the range: "zero" (reads 0) or "hold" (the farthest seen)."""
    sensor_noise: float | tuple[float, ...] = 0.0
    """Gaussian noise σ on each measured observation column (one value, or one per column
    of the observation set without its preview block), in the column's unit (the ``paper``
    set: m/s); drawn per episode from the env's generator; 0 = none
    (`actuation.sensors`)."""
    sensor_bias: float | tuple[float, ...] = 0.0
    """Constant bias on each measured observation column, in its unit; 0 = none."""
    sensor_quantum: float | tuple[float, ...] = 0.0
    """Quantisation step of each measured observation column, in its unit; 0 = none."""
    sensor_delay: int = 0
    """Measurement delay [control steps]: the policy reads the observation of that many
    steps before; 0 = none."""

    actuator_force_max: float | None = None
    """The fully active force actuator u ∈ [−F_max, F_max], in N, at each corner (one
    action per corner, u = F_max·a) instead of the seed's (k_a, c_a); None = the seed's."""
    spread: ParameterSpread | None = None
    """Parameter spread drawn per episode (domain randomisation, `vehicle.spread`): a
    `ParameterSpread`, names joined by "+" ("payload", "tyre", "damper-wear") or a mapping
    of its fields; None = the nominal car every episode. On the half and full car one draw
    per car scales the sprung mass with its inertias, every tyre and every damper
    (`vehicle.spread.spread_fields`)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "spread", spread_from_spec(self.spread))
        roads = (self.roads,) if isinstance(self.roads, str) else tuple(self.roads)
        object.__setattr__(self, "roads", roads)
        if isinstance(self.reward, str):
            object.__setattr__(self, "reward", RewardConfig(name=self.reward))
        if not isinstance(self.speed, (int, float)):
            object.__setattr__(self, "speed", tuple(float(v) for v in self.speed))
        require(is_vehicle_params(self.params), "params", type(self.params).__name__,
                "a vehicle's parameters (" + ", ".join(t.__name__ for t in MODELS) + ")")
        require(len(roads) >= 1 and all(isinstance(r, str) and r.strip() for r in roads),
                "roads", self.roads, "one or more road spec strings, e.g. ('iso:C',)")
        if isinstance(self.speed, tuple):
            lo_hi = self.speed
            require(len(lo_hi) == 2 and all(math.isfinite(v) for v in lo_hi)
                    and 0 < lo_hi[0] <= lo_hi[1], "speed", self.speed,
                    "a number > 0 or a range (min, max) with 0 < min <= max [m/s]")
        else:
            require_positive(self.speed, "speed")
        require_positive(self.dt, "dt")
        for name in ("max_steps", "substeps"):
            value = getattr(self, name)
            require(isinstance(value, int) and not isinstance(value, bool) and value >= 1,
                    name, value, "an integer >= 1")
        try:
            observations.parse(self.observation)
        except ValueError as exc:
            raise InputError(str(exc)) from None
        require(isinstance(self.reward, RewardConfig), "reward", self.reward,
                "a reward name or a RewardConfig")
        if self.stroke is not None:
            require_positive(self.stroke, "stroke")
        if isinstance(self.actuator_semi_active, list):
            object.__setattr__(self, "actuator_semi_active", tuple(self.actuator_semi_active))
        validate_actuator(self.actuator_lag, self.actuator_delay, self.actuator_rate,
                          self.actuator_semi_active, prefix="actuator_")
        if self.actuator_force_max is not None:
            f = self.actuator_force_max
            require(isinstance(f, (int, float)) and not isinstance(f, bool) and math.isfinite(f)
                    and f > 0, "actuator_force_max", f, "None or a force bound > 0 [N]")
            require(self.actuator_semi_active is None, "actuator_semi_active",
                    self.actuator_semi_active, "None with the force actuator (actuator_force_max)")
        if self.spread is not None:
            self.spread.check(self.params)
        validate_preview(self.preview_basis, self.preview_spacing, self.preview_noise,
                         self.preview_bias, self.preview_range, self.preview_beyond,
                         prefix="preview_")
        values = validate_sensors(self.sensor_noise, self.sensor_bias, self.sensor_quantum,
                                  self.sensor_delay, prefix="sensor_")
        for name, value in zip(("sensor_noise", "sensor_bias", "sensor_quantum",
                                "sensor_delay"), values, strict=True):
            object.__setattr__(self, name, value)
        if any(isinstance(v, tuple) for v in values[:3]):    # per column: check the width
            model = self.vehicle
            blocks = observations.layout(self.observation, model.n_states, model.n_corners)
            measured = (blocks["preview"].start if "preview" in blocks
                        else max(b.stop for b in blocks.values()))
            check_width(self.sensors, measured, prefix="sensor_")

    @property
    def actuator(self) -> ActuatorModel:
        """The actuator dynamics of these fields (`actuation.ActuatorModel`)."""
        return ActuatorModel(self.actuator_lag, self.actuator_delay, self.actuator_rate,
                             self.actuator_semi_active)

    @property
    def preview(self) -> PreviewModel:
        """The preview sensor of these fields (`actuation.PreviewModel`); the noise comes from
        the env's Generator, not from a seed."""
        return PreviewModel(self.preview_basis, self.preview_spacing, self.preview_noise,
                            self.preview_bias, self.preview_range, self.preview_beyond)

    @property
    def sensors(self) -> SensorModel:
        """The sensor model of these fields (`actuation.sensors.SensorModel`)."""
        return SensorModel(self.sensor_noise, self.sensor_bias, self.sensor_quantum,
                           self.sensor_delay)

    @property
    def vehicle(self) -> VehicleModel:
        """The vehicle model these parameters belong to (with the force actuator if set)."""
        if self.actuator_force_max is not None:
            return MODELS[type(self.params)](self.params,
                                             force_max=float(self.actuator_force_max))
        return model_for(self.params)

    @property
    def speed_range(self) -> tuple[float, float]:
        """(min, max) vehicle speed [m/s]; equal for a fixed speed."""
        if isinstance(self.speed, tuple):
            return self.speed
        return float(self.speed), float(self.speed)

    @property
    def episode_time(self) -> float:
        """Episode duration max_steps·dt [s]."""
        return self.max_steps * self.dt


ISO_ENV = EnvConfig()
"""The physical default: ISO 8608 classes B–D at their geometric means, 20 m/s, 10 road
samples per 0.01 s step, 10 s episodes, a 0.15 m stroke."""

PAPER_ENV = EnvConfig(roads=("paper:E",), speed=PAPER_SPEED, dt=PAPER_DT,
                      max_steps=PAPER_STEPS, substeps=1, stroke=None)
"""The seed's set-up: a fresh class-E road of the authors' generator each episode, 1 m/s,
1000 steps of 0.01 s, one road sample per step, no stroke limit."""

HALF_ENV = EnvConfig(params=HALF_CAR)
"""The half car (CommonRoad vehicle 1, `vehicle.half_car`) on the ISO env's roads: B–D,
20 m/s, the rear axle on the front's profile L/v later, a 0.15 m stroke."""

FULL_ENV = EnvConfig(params=FULL_CAR)
"""The full car (CommonRoad vehicle 1, `vehicle.full_car`) on the ISO env's roads."""

PRESETS: dict[str, EnvConfig] = {"iso": ISO_ENV, "paper": PAPER_ENV, "half": HALF_ENV,
                                 "full": FULL_ENV}
"""Named configurations, for ``config="paper"`` and the registered ids."""


def resolve_config(config: EnvConfig | str | None = None, **overrides) -> EnvConfig:
    """An `EnvConfig` from a preset name or instance (default "iso"), with field overrides."""
    if config is None:
        config = ISO_ENV
    elif isinstance(config, str):
        require(config in PRESETS, "config", config, f"one of {', '.join(PRESETS)}")
        config = PRESETS[config]
    require(isinstance(config, EnvConfig), "config", type(config).__name__,
            "an EnvConfig or a preset name")
    names = {f.name for f in fields(EnvConfig)}
    for key in overrides:
        require(key in names, "env argument", key, f"one of {', '.join(sorted(names))}")
    return replace(config, **overrides) if overrides else config
