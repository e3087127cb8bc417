"""Rewards of the environments (quarter, half, full car): small pure functions of one step's
outputs.

==========================  ==========================================================
name                        r_t
==========================  ==========================================================
``paper`` (the seed's)      −w_v·|ẋ_b(t+1)|, w_v = 0.1 s/m
``acceleration``            −w_a·|ẍ_b(t)|
``velocity_acceleration``   −(w_v·|ẋ_b(t+1)| + w_a·|ẍ_b(t)|)
``comfort``                 −w_c·a_w(t) − w_travel·max(0, |Δ(t+1)| − Δ_lim)/Δ_lim
                            − w_travel2·(Δ(t+1)/Δ_lim)²
                            − w_tyre·max(0, |F_t(t+1)| − F_static)/F_static
==========================  ==========================================================

On a half or full car the comfort terms are taken at the driver's seat and over the
corners: a_w(t) = √(a_wz² + (0.4·a_wθ)² + (0.63·a_wφ)²), the instantaneous form of ISO
2631-1's point vibration total value, with a_wz the seat's vertical acceleration
(``a_seat``: heave plus the pitch and roll lever arms) weighted by Wk and a_wθ, a_wφ the
pitch and roll accelerations [rad/s²] weighted by We, each filtered causally; the pitch
and roll factors r_y = 0.4, r_x = 0.63 m/rad are the standard's axis factors (`PITCH_FACTOR`,
`ROLL_FACTOR`). The travel hinge and the tyre term are those of the worst corner, each
corner's tyre force relative to its own static load; the quadratic travel term is the mean
of (Δ_c/Δ_lim)² over the corners. On the quarter car (one corner, no rotation) a_w = |a_wz|
with a_wz = Wk(ẍ_b), the same numbers as before the car terms existed.

ẍ_b(t) is the body acceleration at the start of step t with the step's action
applied (the action's immediate effect); ẋ_b(t+1), the deflection
Δ = x_b − x_w and the dynamic tyre force F_t = k_w(x_r − x_w) are taken at the
end of the step, the state the action led to. a_w is ẍ_b weighted by ISO
2631-1 Wk (`suspensionlab.rollout.iso2631.wk_sos`), filtered causally per env at the
control rate (`WkFilter`). F_static = (m_b + m_w)·g: a dynamic tyre force
beyond it means the wheel leaves the road (or twice the static load).

On a step that terminates the episode (physical failure, never the time
limit) the env subtracts ``termination_penalty`` as well: with rewards that
are all negative, ending an episode early would otherwise pay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numba
import numpy as np

from ..common.validation import require, require_nonnegative, require_positive
from .iso2631 import PITCH_FACTOR, ROLL_FACTOR, we_sos, wk_sos

REWARDS = ("paper", "acceleration", "velocity_acceleration", "comfort")
"""Names of the reward functions."""


WEIGHTS = ("w_v", "w_a", "w_c", "w_travel", "w_travel2", "w_tyre")
"""The weights of `RewardWeights` (each >= 0); its other field, ``travel_limit``, is a scale."""


@dataclass(frozen=True)
class RewardWeights:
    """The rewards' weights and travel scale, each default defined here once: the env's
    `RewardConfig` is one, the trainers' configs take their defaults from it."""

    w_v: float = 0.1
    """Weight of |ẋ_b| [s/m] (paper, velocity_acceleration)."""
    w_a: float = 0.01
    """Weight of |ẍ_b| [s²/m] (acceleration, velocity_acceleration)."""
    w_c: float = 0.1
    """Weight of the Wk-weighted |a_w| [s²/m] (comfort)."""
    travel_limit: float = 0.08
    """Deflection |x_b − x_w| beyond which travel is penalized [m] (comfort)."""
    w_travel: float = 1.0
    """Weight of the relative travel excess [-] (comfort)."""
    w_travel2: float = 0.0
    """Weight of the quadratic travel term (Δ/Δ_lim)², mean over the corners [-] (comfort)."""
    w_tyre: float = 1.0
    """Weight of the relative tyre-load excess [-] (comfort)."""

    def __post_init__(self) -> None:
        check_weights(self)


def check_weights(config: object, prefix: str = "reward.") -> None:
    """`InputError` unless the `RewardWeights` fields of `config` (a `RewardWeights`, or a
    trainer's config with the same fields) are allowed: each weight >= 0, the travel limit
    > 0; the message names ``prefix`` + the field."""
    for name in WEIGHTS:
        require_nonnegative(getattr(config, name), f"{prefix}{name}")
    require_positive(config.travel_limit, f"{prefix}travel_limit")


@dataclass(frozen=True)
class _RewardName:
    """The first field of `RewardConfig` (so that ``RewardConfig("comfort")`` names it)."""

    name: str = "paper"
    """One of `REWARDS`."""


@dataclass(frozen=True)
class RewardConfig(RewardWeights, _RewardName):
    """Which reward (``name``), its weights (`RewardWeights`' fields, after the name; only
    those of the named reward are used) and the termination penalty."""

    termination_penalty: float = 10.0
    """Subtracted on a terminating step (physical failure), any reward [-]."""

    def __post_init__(self) -> None:
        require(self.name in REWARDS, "reward", self.name, f"one of {', '.join(REWARDS)}")
        super().__post_init__()
        require_nonnegative(self.termination_penalty, "reward.termination_penalty")

    @property
    def weights(self) -> RewardWeights:
        """The weights alone."""
        return RewardWeights(**{f.name: getattr(self, f.name) for f in fields(RewardWeights)})


@dataclass(frozen=True, eq=False)
class StepOutputs:
    """What one step of n cars produced, the arguments of the reward functions."""

    v_b: np.ndarray
    """Body velocity ẋ_b at the end of the step [m/s], shape (n,)."""
    a_b: np.ndarray
    """Body acceleration ẍ_b at the start of the step, with the step's action [m/s²]."""
    deflection: np.ndarray | None = None
    """x_b − x_w at the end of the step [m], (n,) or per corner (n, C) (comfort only)."""
    tyre_force: np.ndarray | None = None
    """Dynamic tyre force at the end of the step [N], (n,) or (n, C) (comfort only)."""
    a_w: np.ndarray | None = None
    """Weighted seat acceleration up to this step [m/s²], (n,) (comfort only): Wk(ẍ_b) on
    the quarter car, the combined a_w of the module docstring on a car."""


def paper_reward(v_b: np.ndarray, w_v: float = RewardWeights.w_v) -> np.ndarray:
    """The seed's −w_v·|ẋ_b(t+1)|."""
    return -w_v * np.abs(v_b)


def acceleration_reward(a_b: np.ndarray, w_a: float = RewardWeights.w_a) -> np.ndarray:
    """−w_a·|ẍ_b(t)|."""
    return -w_a * np.abs(a_b)


def velocity_acceleration_reward(v_b: np.ndarray, a_b: np.ndarray,
                                 w_v: float = RewardWeights.w_v,
                                 w_a: float = RewardWeights.w_a) -> np.ndarray:
    """−(w_v·|ẋ_b(t+1)| + w_a·|ẍ_b(t)|)."""
    return -(w_v * np.abs(v_b) + w_a * np.abs(a_b))


def comfort_reward(a_w: np.ndarray, deflection: np.ndarray, tyre_force: np.ndarray,
                   static_load: float | np.ndarray,
                   travel_limit: float = RewardWeights.travel_limit,
                   w_c: float = RewardWeights.w_c, w_travel: float = RewardWeights.w_travel,
                   w_tyre: float = RewardWeights.w_tyre,
                   w_travel2: float = RewardWeights.w_travel2) -> np.ndarray:
    """ISO 2631 comfort with travel and tyre-load penalties (module docstring).

    `deflection` and `tyre_force` are (n,) or per corner (n, C), `static_load` [N] a number
    or one per corner (C,): the hinges are the worst corner's, the quadratic term the corner
    mean."""
    d = np.asarray(deflection, dtype=np.float64)
    f = np.asarray(tyre_force, dtype=np.float64)
    travel = np.maximum(np.abs(d) - travel_limit, 0.0) / travel_limit
    tyre = np.maximum(np.abs(f) - static_load, 0.0) / static_load
    quad = (d / travel_limit) ** 2
    if d.ndim == 2:
        travel, quad = travel.max(axis=1), quad.mean(axis=1)
    if f.ndim == 2:
        tyre = tyre.max(axis=1)
    r = w_c * np.abs(a_w) + w_travel * travel + w_tyre * tyre
    if w_travel2:
        r = r + w_travel2 * quad
    return -r


def compute_reward(config: RewardConfig, out: StepOutputs, static_load: float) -> np.ndarray:
    """The configured reward of one step, shape (n,)."""
    c = config
    if c.name == "paper":
        return paper_reward(out.v_b, c.w_v)
    if c.name == "acceleration":
        return acceleration_reward(out.a_b, c.w_a)
    if c.name == "velocity_acceleration":
        return velocity_acceleration_reward(out.v_b, out.a_b, c.w_v, c.w_a)
    return comfort_reward(out.a_w, out.deflection, out.tyre_force, static_load,
                          c.travel_limit, c.w_c, c.w_travel, c.w_tyre, c.w_travel2)


@numba.njit(cache=True)
def _sos_step(sos, zi, x, y):
    """One sample of a cascade of transposed direct-form II sections, per row of zi."""
    for i in range(x.shape[0]):
        v = x[i]
        for s in range(sos.shape[0]):
            out = sos[s, 0] * v + zi[i, s, 0]
            zi[i, s, 0] = sos[s, 1] * v - sos[s, 4] * out + zi[i, s, 1]
            zi[i, s, 1] = sos[s, 2] * v - sos[s, 5] * out
            v = out
        y[i] = v


WEIGHTINGS = {"wk": wk_sos, "we": we_sos}
"""ISO 2631-1 weightings a `WkFilter` can apply: Wk (vertical), We (rotational)."""


class WkFilter:
    """An ISO 2631-1 weighting (Wk by default) as a causal filter with one state per env and
    column, stepped one sample at a time.

    The same sections and arithmetic as ``scipy.signal.sosfilt(wk_sos(fs), ·)``
    with zero initial state, so a stepped sequence equals the offline filter.
    At fs = 100 Hz (the 0.01 s control step) the bilinear transform keeps |Wk|
    within 0.1 dB of the analog filter up to 10 Hz and 1.2 dB at 20 Hz.

    Parameters
    ----------
    n : int
        Envs.
    fs : float
        Sample rate [Hz].
    weighting : {"wk", "we"}
        Wk (`iso2631.wk_sos`) or the rotational We (`iso2631.we_sos`).
    width : int, optional
        Columns filtered per env (a step takes (n, width)); None: one, a step takes (n,).
    """

    def __init__(self, n: int, fs: float, weighting: str = "wk",
                 width: int | None = None) -> None:
        require(math.isfinite(fs) and fs > 0, "fs", fs, "a finite number > 0 [Hz]")
        require(weighting in WEIGHTINGS, "weighting", weighting, "wk or we")
        self.sos = np.ascontiguousarray(WEIGHTINGS[weighting](fs), dtype=np.float64)
        if not np.allclose(self.sos[:, 3], 1.0):
            raise ValueError("weighting sections must be normalized (a0 = 1)")
        self.width = width
        self.zi = np.zeros((n, 1 if width is None else width, self.sos.shape[0], 2))

    def reset(self, idx: np.ndarray | slice = slice(None)) -> None:
        """Zero the state of the envs `idx` (a car at rest has no acceleration)."""
        self.zi[idx] = 0.0

    def step(self, x: np.ndarray) -> np.ndarray:
        """Filter one sample per env (and column): x (n,) or (n, width) → the same shape."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        y = np.empty_like(x)
        zi = self.zi.reshape(-1, *self.zi.shape[2:])
        _sos_step(self.sos, zi, x.reshape(-1), y.reshape(-1))
        return y


class SeatFilter:
    """The comfort reward's a_w of n cars, stepped per control step (module docstring): Wk on
    the seat's vertical acceleration and, on a car that pitches (and rolls), We on the body's
    rotations, combined with the ISO 2631-1 axis factors."""

    def __init__(self, n: int, fs: float, rotations: int = 0) -> None:
        require(rotations in (0, 1, 2), "rotations", rotations, "0, 1 (pitch) or 2 (+ roll)")
        self.wk = WkFilter(n, fs)
        self.we = WkFilter(n, fs, "we", rotations) if rotations else None
        self.factors = np.array((PITCH_FACTOR, ROLL_FACTOR)[:rotations])

    def reset(self, idx: np.ndarray | slice = slice(None)) -> None:
        """Zero the filters of the envs `idx`."""
        self.wk.reset(idx)
        if self.we is not None:
            self.we.reset(idx)

    def step(self, a_z: np.ndarray, a_rot: np.ndarray | None = None) -> np.ndarray:
        """a_w (n,) [m/s²] from the seat's vertical acceleration a_z (n,) [m/s²] and the
        body's pitch (and roll) accelerations a_rot (n, rotations) [rad/s²]."""
        a_wz = self.wk.step(a_z)
        if self.we is None:
            return a_wz
        rot = self.we.step(a_rot) * self.factors
        return np.sqrt(a_wz**2 + (rot**2).sum(axis=1))
