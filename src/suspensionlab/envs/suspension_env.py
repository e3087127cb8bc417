"""`SuspensionEnv`: a quarter, half or full car with active springs and dampers as a Gymnasium env.

`QuarterCarEnv`, its name before the half and full car, is the same class under a deprecated
name (`suspensionlab.envs`)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ..common.validation import require
from ..roads.profile import RoadProfile
from ..roads.two_track import TwoTrackRoad
from ..rollout import observations
from .config import EnvConfig, resolve_config
from .core import EnvBatch


def spaces(config: EnvConfig) -> tuple[gym.spaces.Box, gym.spaces.Box]:
    """(observation space, action space) of one env, sized by its vehicle."""
    model = config.vehicle
    dim = observations.dimension(config.observation, model.n_states, model.n_corners)
    obs = gym.spaces.Box(-np.inf, np.inf, shape=(dim,), dtype=np.float32)
    act = gym.spaces.Box(-1.0, 1.0, shape=(model.n_actuators,), dtype=np.float32)
    return obs, act


def check_options(options: dict[str, Any] | None, allowed: tuple[str, ...] = ("road", "speed")
                  ) -> tuple[Any, Any]:
    """(road, speed) from reset options; None where not given."""
    options = options or {}
    unknown = set(options) - set(allowed)
    require(not unknown, "reset option", sorted(unknown), f"one of {', '.join(allowed)}")
    return options.get("road"), options.get("speed")


def check_speed(speed: Any) -> float:
    """A given episode speed [m/s] as a float, or an error naming it."""
    ok = isinstance(speed, (int, float, np.floating, np.integer)) and np.isfinite(speed)
    require(ok and speed > 0, "options['speed']", speed, "a finite number > 0 [m/s]")
    return float(speed)


class SuspensionEnv(gym.Env):
    """Active suspension of a vehicle: the agent sets k_a and c_a of every corner every dt.

    The tables below are the 2-DOF quarter car's (one corner); the half and full car
    follow them per corner (see below). Registered as ``suspensionlab/QuarterCar-v0``
    (``config="iso"``: ISO 8608
    roads of classes B–D at their geometric means, 20 m/s, 10 road samples per
    step, 0.15 m stroke) and ``suspensionlab/QuarterCarPaper-v0``
    (``config="paper"``: the seed's set-up, a fresh class-E road of the
    authors' generator each episode, 1 m/s, 1000 steps of 0.01 s, one road
    sample per step). Any `EnvConfig` field can be overridden by keyword,
    e.g. ``gymnasium.make("suspensionlab/QuarterCarPaper-v0", max_steps=50)``;
    ``actuator_lag`` [s], ``actuator_delay`` [steps], ``actuator_rate`` and
    ``actuator_semi_active`` put an actuator model between the action and the
    plant (`actuation`; off by default, so the ids' behaviour is unchanged).
    ``actuator_force_max`` [N] replaces the (c_a, k_a) actuator by the fully active force
    actuator: one action, u = F_max·a [N] ("u" in the step info); ``params.nonlinear``
    switches on plant nonlinearities and ``spread`` draws the car per episode
    (`vehicle.nonlinear`, `vehicle.spread`), all off by default.

    The same class serves ``suspensionlab/HalfCar-v1`` (``config="half"``) and
    ``suspensionlab/FullCar-v1`` (``config="full"``): the vehicle follows from
    ``params`` (`vehicle.registry`), and the tables below then hold per corner
    (C = 2 or 4, in the order f, r or fl, fr, rl, rr): the observation has each block C
    wide (block-major, 6C for ``paper``), the action is (c_a, k_a) per corner (2C), the
    state is the car's (z, θ[, φ], the wheels, their rates) and the info holds the car's
    outputs (``a_pitch``[, ``a_roll``], ``a_seat`` and per-corner arrays). Every signal of a
    car follows ISO 8855: x forward, y left, z up, pitch positive nose down, roll positive
    right side down (the table of docs/guide/physics.md).

    **Dynamics.** State [x_b, x_w, ẋ_b, ẋ_w] (absolute, from the static
    equilibrium); suspension force F = −(k_b + k_a)(x_b − x_w) − (c_b + c_a)(ẋ_b
    − ẋ_w) on the body, −F and the tyre force k_w(x_r − x_w) on the wheel. The
    action is held over the step; the road enters as `substeps` held samples
    (`vehicle.quarter_car.step`, RK4). Each episode starts at rest on the
    road: x_b = x_w = x_r(0), ẋ_b = ẋ_w = 0.

    **Observation** (float32 Box, unbounded), the ``observation`` set of
    `suspensionlab.rollout.observations`; the default, the seed's ``paper`` set:

    ===  ==============  =======  ================================================
    idx  name            unit     meaning
    ===  ==============  =======  ================================================
    0    ẋ_b(t)          m/s      body velocity
    1    ẋ_w(t)          m/s      wheel velocity
    2    ẋ_r(t)          m/s      road velocity (x_r(t) − x_r(t − dt))/dt
    3    ẋ_b(t − dt)     m/s      the same one step earlier
    4    ẋ_w(t − dt)     m/s
    5    ẋ_r(t − dt)     m/s
    ===  ==============  =======  ================================================

    At t = 0 the previous values equal the current ones and ẋ_r(0) = 0, so the
    first observation is all zeros. Also selectable: ``state`` (x_b, x_w, ẋ_b,
    ẋ_w, x_r, ẋ_r), ``extended`` (paper + x_b − x_w [m] + ẍ_b(t) [m/s²]),
    ``preview:N`` (paper + x_r(t + j·dt) − x_r(t) [m], j = 1..N).

    **Action** (float32 Box [−1, 1]²; outside values are clipped, non-finite
    values raise ValueError), mapped by `vehicle.action_to_actuator`:

    ===  ======  ==================================================================
    idx  sets    mapping (Table I bounds)
    ===  ======  ==================================================================
    0    c_a     600·a0 [N·s/m]  (range [−600, 600])
    1    k_a     5000·a1 if a1 > 0 else 2500·a1 [N/m]  (range [−2500, 5000])
    ===  ======  ==================================================================

    **Reward** (`suspensionlab.rollout.rewards`), by default the seed's
    r_t = −0.1·|ẋ_b(t+1)|; alternatives ``acceleration``,
    ``velocity_acceleration`` and ``comfort`` (ISO 2631 Wk-weighted ẍ_b with
    travel and tyre-load penalties).

    **Episode end.** Truncated after ``max_steps`` steps (the time limit, never
    a termination). Terminated only on physical failure: a non-finite state, or
    |x_b − x_w| beyond ``stroke`` (off when None, as in the paper env), with
    ``info["termination_reason"]`` = "non_finite_state" or "stroke_exceeded",
    and the reward of that step is lowered by ``reward.termination_penalty``.

    **Info** of `step`, at the start of the step with its action applied (the
    same quantities as row t of `rollout.SimulationRecord`): every output of
    the vehicle (`VehicleModel.outputs`), for the quarter car ``a_b`` (ẍ_b
    [m/s²]), ``v_b`` [m/s], ``deflection`` (x_b − x_w [m]),
    ``suspension_force`` [N], ``actuator_force`` [N], ``actuator_power``
    (F_a·(ẋ_b − ẋ_w) [W]), ``tyre_force`` (dynamic, [N]), ``c_a`` [N·s/m],
    ``k_a`` [N/m]. Info of `reset`: ``speed`` [m/s]; with a parameter spread (``spread``)
    also the episode's drawn ``m_b`` [kg], ``k_w`` [N/m] and ``c_b`` [N·s/m].

    **Versions** (docs/changelog.md, "Environment versions"). ``QuarterCar-v0`` and
    ``QuarterCarPaper-v0``: the first versions. ``HalfCar-v1`` and ``FullCar-v1``: pitch
    positive nose down (ISO 8855; v0 had it nose up), which flips the sign of θ and θ̇ in
    the ``state`` observations and of ``a_pitch`` in the info; the ``paper``,
    ``extended`` and ``preview`` observations, the rewards and the dynamics are those of
    v0. The v0 car ids are gone (``gymnasium.make`` names v1).

    **Randomness.** All draws come from ``self.np_random`` (seeded by
    ``reset(seed=...)``): per episode the road spec (if several), the speed (if
    a range), then the road. ``reset(options={"road": RoadProfile, "speed":
    float})`` drives a given road (for evaluation) instead of drawing one.
    """

    metadata = {"render_modes": []}

    def __init__(self, config: EnvConfig | str | None = None, render_mode: str | None = None,
                 **overrides: Any) -> None:
        require(render_mode is None, "render_mode", render_mode, "None (no rendering)")
        self.config = resolve_config(config, **overrides)
        self.observation_space, self.action_space = spaces(self.config)
        self._batch = EnvBatch(self.config, 1)
        self._started = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        road, speed = check_options(options)
        require(road is None or isinstance(road, (RoadProfile, TwoTrackRoad)), "options['road']",
                type(road).__name__, "a RoadProfile")
        speeds = None if speed is None else [check_speed(speed)]
        obs, info = self._batch.reset(np.zeros(1, dtype=np.intp), [self.np_random],
                                      roads=[road], speeds=speeds)
        self._started = True
        return obs[0], {key: float(value[0]) for key, value in info.items()}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._started:
            raise RuntimeError(f"{type(self).__name__}.step called before reset")
        action = np.asarray(action, dtype=np.float64)
        shape = self.action_space.shape
        if action.shape != shape:
            raise ValueError(f"action has shape {action.shape}: must be {shape}")
        obs, reward, terminated, truncated, info, reasons = self._batch.step(action[None])
        out = {key: _scalar(info[key][0]) for key in self._batch.info_keys}
        if reasons is not None:
            out["termination_reason"] = reasons[0]
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), out


def _scalar(value: np.ndarray) -> float | np.ndarray:
    """One env's info value: a float, or an array for a per-corner output."""
    return float(value) if np.ndim(value) == 0 else np.array(value)
