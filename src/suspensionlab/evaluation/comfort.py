"""Ride comfort after ISO 2631-1: Wk-weighted RMS, vibration dose value, the comfort scale.

The weighting itself is `suspensionlab.rollout.iso2631` (Wk, vertical whole-body
vibration). Here:

- `weighted_rms`: a_w = sqrt(mean(a_w(t)²)) of the Wk-weighted body acceleration,
  pooled over all runs and samples [m/s²];
- `vdv`: the fourth-power vibration dose value VDV = (∫ a_w(t)⁴ dt)^(1/4) of
  each run [m/s^1.75];
- `comfort_category`: the place of an a_w on the scale of ISO 2631-1 Annex C
  (public transport reactions).

Annex C's ranges overlap on purpose (reactions depend on more than a_w)::

    a_w < 0.315               not uncomfortable
    0.315 <= a_w < 0.63       a little uncomfortable
    0.5   <= a_w < 1.0        fairly uncomfortable
    0.8   <= a_w < 1.6        uncomfortable
    1.25  <= a_w < 2.5        very uncomfortable
    a_w >= 2.0                extremely uncomfortable

We keep the overlaps: a value inside two ranges gets both labels joined by
" / " (e.g. 0.55 m/s² → "a little uncomfortable / fairly uncomfortable"),
each range closed below and open above, so every a_w >= 0 has one or two
labels and the labels only ever get worse as a_w grows.
"""

from __future__ import annotations

import math

import numpy as np

from ..rollout.iso2631 import wk_weight

COMFORT_SCALE: tuple[tuple[float, float, str], ...] = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
)
"""ISO 2631-1 Annex C: (lower bound, upper bound, label), a_w in [m/s²], [lower, upper)."""


def comfort_category(a_w: float) -> str:
    """The ISO 2631-1 Annex C label of a Wk-weighted RMS acceleration a_w [m/s²].

    In the overlaps of the scale both labels are returned, joined by " / ".

    Raises
    ------
    ValueError
        For a negative or non-finite a_w.
    """
    if not (math.isfinite(a_w) and a_w >= 0):
        raise ValueError(f"a_w = {a_w!r}: must be a finite number >= 0 [m/s²]")
    return " / ".join(label for lo, hi, label in COMFORT_SCALE if lo <= a_w < hi)


def weighted_acceleration(a_b: np.ndarray, dt: float, rotational: bool = False) -> np.ndarray:
    """Wk-weighted body acceleration a_w(t) [m/s²] of each run (K, T) sampled every dt [s];
    with ``rotational``, a rotational acceleration [rad/s²] weighted by We."""
    from ..rollout.iso2631 import we_response

    return wk_weight(np.atleast_2d(a_b), 1.0 / dt, axis=-1,
                     response=we_response if rotational else None)


def weighted_rms(a_b: np.ndarray, dt: float) -> float:
    """Wk-weighted RMS acceleration [m/s²], pooled over all runs and samples of a_b (K, T)."""
    return float(np.sqrt(np.mean(weighted_acceleration(a_b, dt) ** 2)))


def vdv(a_w: np.ndarray, dt: float) -> np.ndarray:
    """Fourth-power vibration dose value (∫ a_w⁴ dt)^(1/4) [m/s^1.75] along the last axis.

    Parameters
    ----------
    a_w : ndarray, [m/s²]
        A *weighted* acceleration (see `weighted_acceleration`), shape (..., T).
    dt : float, [s]
        Sampling interval; the integral is the rectangle sum dt·Σ a_w⁴.

    Returns
    -------
    ndarray, shape (...), [m/s^1.75]
    """
    return (dt * np.sum(np.asarray(a_w, dtype=np.float64) ** 4, axis=-1)) ** 0.25
