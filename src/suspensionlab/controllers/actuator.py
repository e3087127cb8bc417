"""Realising a desired actuator force with the bounded spring and damper (k_a, c_a).

The controlled part of the suspension force on the body is

    F_a = −k_a·d − c_a·ḋ,   d = x_b − x_w [m],  ḋ = ẋ_b − ẋ_w [m/s],

linear in (k_a, c_a) over the box [k_a_min, k_a_max] × [c_a_min, c_a_max]
(`QuarterCarParams`). At a given (d, ḋ) the achievable forces form an
interval; `realise_force` projects a desired force onto it and picks one
deterministic setting that achieves the projected force: the one closest to
the passive setting (0, 0) in range-normalised units (k_a / (k_a_max − k_a_min),
c_a / (c_a_max − c_a_min)), i.e. the least actuator effort. At f_a = 0 it is
the passive setting; with d = ḋ = 0 no force is achievable and (0, 0) is used.

`FeedbackLaw` is the base of the classic laws: a stateless map from an
observation batch to (k_a, c_a), turned into normalised actions by
`vehicle.actuator_to_action`, so every law obeys the same bounds as the policy.
"""

from __future__ import annotations

import numpy as np

from ..vehicle.params import PAPER, QuarterCarParams, actuator_to_action


def achievable_force_range(d: np.ndarray, d_dot: np.ndarray,
                           params: QuarterCarParams = PAPER) -> tuple[np.ndarray, np.ndarray]:
    """Smallest and largest actuator force −k_a·d − c_a·ḋ over the actuator box [N].

    Parameters
    ----------
    d : ndarray, shape (n,), [m]
        Suspension deflection x_b − x_w.
    d_dot : ndarray, shape (n,), [m/s]
        Deflection rate ẋ_b − ẋ_w.

    Returns
    -------
    f_min, f_max : ndarray, shape (n,), [N]
    """
    d = np.asarray(d, dtype=np.float64)
    d_dot = np.asarray(d_dot, dtype=np.float64)
    fk = np.stack([-params.k_a_min * d, -params.k_a_max * d])
    fc = np.stack([-params.c_a_min * d_dot, -params.c_a_max * d_dot])
    return fk.min(0) + fc.min(0), fk.max(0) + fc.max(0)


def realise_force(f_a: np.ndarray, d: np.ndarray, d_dot: np.ndarray,
                  params: QuarterCarParams = PAPER) -> tuple[np.ndarray, np.ndarray]:
    """(k_a, c_a) in bounds whose force −k_a·d − c_a·ḋ is the achievable one closest to f_a.

    Parameters
    ----------
    f_a : ndarray, shape (n,), [N]
        Desired actuator force on the body (positive pushes the body up).
    d : ndarray, shape (n,), [m]
        Suspension deflection x_b − x_w.
    d_dot : ndarray, shape (n,), [m/s]
        Deflection rate ẋ_b − ẋ_w.
    params : QuarterCarParams
        Supplies the bounds of k_a and c_a.

    Returns
    -------
    k_a : ndarray, shape (n,), [N/m]
    c_a : ndarray, shape (n,), [N·s/m]
        Among the settings achieving the projected force, the one of least
        range-normalised norm (see the module docstring).
    """
    f_a, d, d_dot = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64)
                                          for x in (f_a, d, d_dot)))
    f_min, f_max = achievable_force_range(d, d_dot, params)
    f = np.clip(f_a, f_min, f_max)
    s_k = params.k_a_max - params.k_a_min
    s_c = params.c_a_max - params.c_a_min
    s_k = s_k if s_k > 0 else 1.0
    s_c = s_c if s_c > 0 else 1.0
    # Normalised coordinates p = (k_a/s_k, c_a/s_c); constraint a·p = −f with a = (d·s_k, ḋ·s_c).
    a = np.stack([d * s_k, d_dot * s_c], axis=-1)
    norm2 = np.sum(a * a, axis=-1)
    safe = np.where(norm2 > 0, norm2, 1.0)
    p_star = (-f / safe)[..., None] * a                    # least-norm point on the line
    u = np.stack([-a[..., 1], a[..., 0]], axis=-1) / np.sqrt(safe)[..., None]
    lo = np.array([params.k_a_min / s_k, params.c_a_min / s_c])
    hi = np.array([params.k_a_max / s_k, params.c_a_max / s_c])
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - p_star) / u
        t2 = (hi - p_star) / u
    moving = np.abs(u) > 1e-300
    s_lo = np.max(np.where(moving, np.minimum(t1, t2), -np.inf), axis=-1)
    s_hi = np.min(np.where(moving, np.maximum(t1, t2), np.inf), axis=-1)
    s_lo = np.where(norm2 > 0, s_lo, 0.0)                  # no force achievable: s unused
    s_hi = np.where(norm2 > 0, s_hi, 0.0)
    # Clip s = 0 into [s_lo, s_hi]; s_lo > s_hi only by rounding at a corner: take the middle.
    s = np.where(s_lo > s_hi, 0.5 * (s_lo + s_hi), np.clip(0.0, s_lo, s_hi))
    p = np.clip(p_star + s[..., None] * u, lo, hi)
    p = np.where((norm2 > 0)[..., None], p, 0.0)
    return p[..., 0] * s_k, p[..., 1] * s_c


def damping_for_force(f: np.ndarray, d_dot: np.ndarray, params: QuarterCarParams = PAPER
                      ) -> np.ndarray:
    """c_a in bounds whose force −(c_b + c_a)·ḋ of the whole damper is closest to f [N·s/m].

    The damper of the classic semi-active laws is the total c_b + c_a (900–2100 N·s/m
    with Table I); ḋ = 0 gives the smallest damping.
    """
    f = np.asarray(f, dtype=np.float64)
    d_dot = np.asarray(d_dot, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        c_total = np.where(d_dot != 0, -f / np.where(d_dot != 0, d_dot, 1.0), -np.inf)
    return np.clip(c_total - params.c_b, params.c_a_min, params.c_a_max)


def switch(on: np.ndarray, low: float, high: float) -> np.ndarray:
    """`high` where `on`, else `low` (the on/off laws' two states)."""
    return np.where(on, high, low)


class FeedbackLaw:
    """Base of the stateless classic laws: observation → (k_a, c_a) → normalised action.

    Subclasses set `observation` and implement `actuator(obs) -> (k_a, c_a)`.
    """

    name = "law"
    observation = "paper"
    force_max: float | None = None
    """A law with `desired_force` may drive the fully active force actuator instead: its
    bound F_max [N] (one action u/F_max); None = realise the force with (k_a, c_a)."""

    def __init__(self, params: QuarterCarParams = PAPER, name: str | None = None) -> None:
        self.params = params
        if name is not None:
            self.name = name

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        """Stateless: nothing to clear."""

    def actuator(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Observations (n, d) → k_a (n,) [N/m], c_a (n,) [N·s/m] inside the bounds."""
        raise NotImplementedError

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Observations (n, d) → normalised actions (n, 2) in [−1, 1] (a0 → c_a, a1 → k_a);
        with `force_max`, (n, 1) = clip(desired force/F_max, −1, 1)."""
        obs = np.asarray(obs, dtype=np.float64)
        if self.force_max is not None:
            return np.clip(self.desired_force(obs) / self.force_max, -1.0, 1.0)[:, None]
        k_a, c_a = self.actuator(obs)
        n = obs.shape[0]
        return actuator_to_action(np.broadcast_to(k_a, (n,)), np.broadcast_to(c_a, (n,)),
                                  self.params)

    def gains(self) -> dict[str, float]:
        """The law's free gains (for tables and the tuning script)."""
        return {}

    def __repr__(self) -> str:
        g = ", ".join(f"{k}={v:g}" for k, v in self.gains().items())
        return f"{type(self).__name__}({g})"
