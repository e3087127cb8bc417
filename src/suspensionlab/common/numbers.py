"""Small numeric definitions shared by layers that may not import each other."""

from __future__ import annotations

import math

import numpy as np


def percent_change(value: float, reference: float) -> float:
    """100·(value − reference)/reference [%]; 0 when both are 0, NaN when only the reference is.

    The one definition of every "% change vs passive" (evaluation tables, the
    trainer's model selection, the shipped policy's numbers).
    """
    if reference == 0:
        return 0.0 if value == 0 else math.nan
    return 100.0 * (value - reference) / reference


SEED_Q3 = 75.0
"""The seed's "Q3": the 75th percentile (linear interpolation, `numpy.percentile`'s default,
as the authors' code computes it) [%]."""


def seed_statistics(x) -> tuple[float, float]:
    """(mean, Q3) of |x| pooled over all its samples: the seed's Table II "overall" and "Q3".

    The one definition of both, for the evaluation's metrics (`evaluation.metrics`) and the
    trainers' model selection on the same quantities.
    """
    a = np.abs(np.asarray(x, dtype=np.float64))
    return float(a.mean()), float(np.percentile(a, SEED_Q3))
