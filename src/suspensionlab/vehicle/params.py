"""Quarter-car parameters (the seed's Table I) and the actuator's action map."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numba
import numpy as np

from ..common.validation import (
    InputError,
    require,
    require_finite,
    require_nonnegative,
    require_positive,
)
from .nonlinear import OFF, Nonlinearities

ACTUATOR_RANGES = {"k_a_min": (-1e8, 1e8), "k_a_max": (-1e8, 1e8), "c_a_min": (-1e7, 1e7),
                   "c_a_max": (-1e7, 1e7), "g": (0.1, 100.0)}
"""Plausible values of the actuator bounds [N/m, N·s/m] and of g [m/s²] (the Moon's 1.6 to
beyond Jupiter's 25): wide enough for any road vehicle, narrow enough that a typo
(``1e308``, ``1e-300``) is refused instead of overflowing the physics to NaN."""
QUARTER_CAR_RANGES = {**ACTUATOR_RANGES, "m_b": (1.0, 1e5), "m_w": (0.1, 1e4),
                      "k_b": (1.0, 1e8), "c_b": (0.0, 1e7), "k_w": (1.0, 1e9),
                      "c_w": (0.0, 1e7)}
"""Plausible quarter-car parameters [kg, N/m, N·s/m]: from a scale model's corner to a
heavy truck's (the seed's car: 450 kg, 45 kg, 15 kN/m, 1.5 kN·s/m, 150 kN/m, 0)."""
HALF_CAR_RANGES = {**ACTUATOR_RANGES, "m_s": (1.0, 1e5), "I_y": (0.01, 1e7),
                   "a": (0.01, 20.0), "b": (0.01, 20.0), "m_wf": (0.1, 2e4),
                   "m_wr": (0.1, 2e4), "k_sf": (1.0, 2e8), "k_sr": (1.0, 2e8),
                   "c_sf": (0.0, 2e7), "c_sr": (0.0, 2e7), "k_tf": (1.0, 2e9),
                   "k_tr": (1.0, 2e9), "c_tf": (0.0, 2e7), "c_tr": (0.0, 2e7),
                   "x_seat": (-20.0, 20.0)}
"""Plausible half-car parameters [kg, kg·m², m, N/m, N·s/m]: the quarter car's per axle
(the half car's corner is an axle, both wheels together: twice a corner's limits), a
pitch inertia and axle distances from a scale model to a long truck (CommonRoad vehicle 1:
1095 kg, 1342 kg·m², 0.88 m and 1.51 m)."""
FULL_CAR_RANGES = {**HALF_CAR_RANGES, "I_x": (0.01, 1e7), "t_f": (0.01, 5.0),
                   "t_r": (0.01, 5.0), "k_arb_f": (0.0, 1e8), "k_arb_r": (0.0, 1e8),
                   "y_seat": (-5.0, 5.0)}
"""Plausible full-car parameters: the half car's, a roll inertia, track widths and
anti-roll-bar stiffnesses (CommonRoad vehicle 1: 244 kg·m², 1.39 m and 1.42 m, no bars)."""


@dataclass(frozen=True)
class ActuatorBounds:
    """The seed's (c_a, k_a) actuator bounds, on every corner of every vehicle, and g.

    The vehicles' parameter dataclasses derive from it, so the bounds, their checks and
    the action map (`action_setting`) are written once.
    """

    k_a_min: float = -2500.0
    """Lower bound of the actuator's added stiffness k_a [N/m]."""
    k_a_max: float = 5000.0
    """Upper bound of the actuator's added stiffness k_a [N/m]."""
    c_a_min: float = -600.0
    """Lower bound of the actuator's added damping c_a [N·s/m]."""
    c_a_max: float = 600.0
    """Upper bound of the actuator's added damping c_a [N·s/m]."""
    g: float = 9.81
    """Gravitational acceleration [m/s²], for the static tyre loads only."""

    def _validate(self, positive: tuple[str, ...], nonnegative: tuple[str, ...],
                  springs: tuple[str, ...], dampers: tuple[str, ...],
                  ranges: dict[str, tuple[float, float]] = ACTUATOR_RANGES) -> None:
        """Every field finite; the named ones positive or >= 0, and in their plausible
        `ranges`; the bounds ordered, and each named passive spring and damper kept
        physical over the actuator's whole range."""
        for f in fields(self):
            if f.name != "nonlinear":
                require_finite(getattr(self, f.name), f.name)
        for name in (*positive, "g"):
            require_positive(getattr(self, name), name)
        for name in nonnegative:
            require_nonnegative(getattr(self, name), name)
        for name, (lo, hi) in ranges.items():
            v = getattr(self, name)
            require(lo <= v <= hi, name, v, f"in [{lo:g}, {hi:g}] (a plausible value)")
        require(self.k_a_min <= self.k_a_max, "k_a_min", self.k_a_min,
                f"<= k_a_max ({self.k_a_max})")
        require(self.c_a_min <= self.c_a_max, "c_a_min", self.c_a_min,
                f"<= c_a_max ({self.c_a_max})")
        for name in springs:
            k = getattr(self, name)
            require(k + self.k_a_min > 0, "k_a_min", self.k_a_min,
                    f"> -{name} ({-k}) so that {name} + k_a stays positive")
        for name in dampers:
            c = getattr(self, name)
            require(c + self.c_a_min >= 0, "c_a_min", self.c_a_min,
                    f">= -{name} ({-c}) so that {name} + c_a stays non-negative")


def coerce_nonlinear(params) -> None:
    """``params.nonlinear`` as a `Nonlinearities` (a mapping of its fields is accepted);
    InputError otherwise. For the vehicles' frozen parameter dataclasses."""
    nl = params.nonlinear
    if isinstance(nl, dict):
        names = {f.name for f in fields(Nonlinearities)}
        for key in nl:
            require(key in names, "nonlinear", key, f"a field of {', '.join(sorted(names))}")
        object.__setattr__(params, "nonlinear", Nonlinearities(**nl))
    elif not isinstance(nl, Nonlinearities):
        raise InputError(f"nonlinear = {nl!r}: must be a Nonlinearities or a mapping of "
                         "its fields")


@dataclass(frozen=True)
class _PassiveQuarterCar:
    """The seed's Table I passive quarter car: masses, springs and dampers."""

    m_b: float = 450.0
    """Sprung (quarter body) mass [kg]."""
    m_w: float = 45.0
    """Unsprung (wheel) mass [kg]."""
    k_b: float = 15000.0
    """Passive suspension stiffness [N/m]."""
    c_b: float = 1500.0
    """Passive suspension damping [N·s/m]."""
    k_w: float = 150000.0
    """Tyre stiffness [N/m]."""
    c_w: float = 0.0
    """Tyre damping [N·s/m]."""


@dataclass(frozen=True)
class QuarterCarParams(ActuatorBounds, _PassiveQuarterCar):
    """Physical parameters of a 2-DOF quarter car with a controllable spring and damper.

    Defaults are the seed's Table I, in its order: the passive car's fields first, then the
    actuator bounds and g of `ActuatorBounds` (whose fields, defaults and checks these are:
    a dataclass lists its bases' fields from the last base to the first), then
    `nonlinear`.
    """

    nonlinear: Nonlinearities = field(default_factory=lambda: OFF)
    """Plant nonlinearities (unilateral tyre, bump stops, progressive spring, asymmetric
    damper; `vehicle.nonlinear`), all off by default; a mapping of its fields is accepted."""

    def __post_init__(self) -> None:
        coerce_nonlinear(self)
        self._validate(positive=("m_b", "m_w", "k_b", "k_w"), nonnegative=("c_b", "c_w"),
                       springs=("k_b",), dampers=("c_b",), ranges=QUARTER_CAR_RANGES)

    @property
    def static_tyre_load(self) -> float:
        """Static tyre load (m_b + m_w)·g [N]."""
        return (self.m_b + self.m_w) * self.g


PAPER = QuarterCarParams()
"""The seed's Table I."""


def make_action_map(clip, select):
    """The actuator's action map, written once: (setting_of, force_of) on the given operations.

    ``clip(a)`` clips to [−1, 1] and ``select(cond, x, y)`` picks x where cond holds, else y;
    the map is built from them for numba scalars (`setting_of`, `force_of`: the numpy path
    through `action_setting`, the envs' fused step `rollout.fused`), numpy arrays
    (`NUMPY_MAP`) and torch tensors (`rollout.differentiable`), so every closed loop runs
    the same statement. With the seed's actuator, per corner

        c_a = c_a_max·a0 if a0 > 0 else −c_a_min·a0,   k_a = k_a_max·a1 if a1 > 0 else −k_a_min·a1

    (a0 → damping, a1 → stiffness, each side of 0 to its own bound; Table I: c_a = 600·a0,
    k_a = 5000·a1 or 2500·a1); with the force actuator u = F_max·a. Actions are clipped
    first.
    """

    def setting_of(a0, a1, c_lo, c_hi, k_lo, k_hi):
        """(c_a, k_a) [N·s/m, N/m] of the action (a0, a1), bounds c_lo..c_hi, k_lo..k_hi."""
        a0 = clip(a0)
        a1 = clip(a1)
        return select(a0 > 0, c_hi * a0, -c_lo * a0), select(a1 > 0, k_hi * a1, -k_lo * a1)

    def force_of(a, f_max):
        """The force actuator's u = F_max·a [N] of the action a."""
        return f_max * clip(a)

    return setting_of, force_of


_njit_inline = numba.njit(inline="always", cache=True)
_clip_nb = _njit_inline(lambda a: min(max(a, -1.0), 1.0))
_select_nb = _njit_inline(lambda cond, x, y: x if cond else y)
setting_of, force_of = (_njit_inline(f) for f in make_action_map(_clip_nb, _select_nb))
"""`make_action_map` on numba scalars (compiled into the kernels that call them)."""
NUMPY_MAP = make_action_map(lambda a: np.clip(a, -1.0, 1.0), np.where)
"""`make_action_map` on numpy arrays: (setting_of, force_of)."""


@numba.njit(cache=True)
def _action_map(action, c_lo, c_hi, k_lo, k_hi, out):
    """out[i] = (c_a, k_a) of action[i] (clipped); False if any entry is not finite."""
    for i in range(action.shape[0]):
        a0 = action[i, 0]
        a1 = action[i, 1]
        if not (math.isfinite(a0) and math.isfinite(a1)):
            return False
        out[i, 0], out[i, 1] = setting_of(a0, a1, c_lo, c_hi, k_lo, k_hi)
    return True


def action_setting(action: np.ndarray, params: QuarterCarParams = PAPER) -> np.ndarray:
    """Normalised actions (..., 2) in [−1, 1] → settings (..., 2) = (c_a, k_a), action order.

    The authors' order and asymmetric map: a0 → damping, c_a = c_a_max·a0 for
    a0 > 0 else −c_a_min·a0; a1 → stiffness, k_a = k_a_max·a1 for a1 > 0 else
    −k_a_min·a1. With Table I: c_a = 600·a0, k_a = 5000·a1 or 2500·a1. Actions
    are clipped to [−1, 1]; non-finite entries raise ValueError. (A numba loop:
    this runs every control step of every env.)
    """
    a = np.asarray(action, dtype=np.float64)
    if a.shape[-1:] != (2,):
        raise ValueError(f"action has shape {a.shape}: must be (..., 2)")
    flat = np.ascontiguousarray(a.reshape(-1, 2))
    out = np.empty_like(flat)
    p = params
    if not _action_map(flat, p.c_a_min, p.c_a_max, p.k_a_min, p.k_a_max, out):
        raise ValueError(f"action contains non-finite values: {a[~np.isfinite(a)][:3]}")
    return out.reshape(a.shape)


def force_setting(action: np.ndarray, force_max: float, n_actuators: int) -> np.ndarray:
    """The force actuator's settings u = F_max·clip(a) [N] of actions (..., n_actuators)
    (`make_action_map`); a wrong width or a non-finite entry raises ValueError."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape[-1:] != (n_actuators,):
        raise ValueError(f"action has shape {a.shape}: must be (..., {n_actuators}) "
                         "(force actuator)")
    if not np.isfinite(a).all():
        raise ValueError(f"action contains non-finite values: {a[~np.isfinite(a)][:3]}")
    return NUMPY_MAP[1](a, force_max)


def action_to_actuator(action: np.ndarray, params: QuarterCarParams = PAPER
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Map normalized actions in [-1, 1]² to (k_a, c_a) (`action_setting`, by name).

    Parameters
    ----------
    action : ndarray, shape (..., 2), [-]
        Clipped to [-1, 1] here; non-finite entries raise ValueError.

    Returns
    -------
    k_a : ndarray, shape (...), [N/m]
    c_a : ndarray, shape (...), [N·s/m]
    """
    s = action_setting(action, params)
    return s[..., 1], s[..., 0]


def actuator_to_action(k_a: np.ndarray, c_a: np.ndarray, params: QuarterCarParams = PAPER
                       ) -> np.ndarray:
    """Inverse of `action_to_actuator` for (k_a, c_a) inside the bounds; shape (n, 2)."""
    k_a = np.clip(np.asarray(k_a, dtype=np.float64), params.k_a_min, params.k_a_max)
    c_a = np.clip(np.asarray(c_a, dtype=np.float64), params.c_a_min, params.c_a_max)
    a0 = np.where(c_a > 0, c_a / params.c_a_max if params.c_a_max else 0.0,
                  c_a / -params.c_a_min if params.c_a_min else 0.0)
    a1 = np.where(k_a > 0, k_a / params.k_a_max if params.k_a_max else 0.0,
                  k_a / -params.k_a_min if params.k_a_min else 0.0)
    return np.stack([a0, a1], axis=-1)
