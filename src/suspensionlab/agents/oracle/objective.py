"""The road-aware optimum's objectives by name: `parse_objective` (for `optimize` and `lbfgs`)."""

from __future__ import annotations

import math

from ...common.validation import InputError

OBJECTIVES = ("v_b", "a_b", "mix:W")
"""Objective names; W in mix:W is the weight of mean |ẋ_b| in [0, 1]."""


def parse_objective(objective: str) -> float:
    """Weight W of mean |ẋ_b| (1 for "v_b", 0 for "a_b", W for "mix:W")."""
    if objective == "v_b":
        return 1.0
    if objective == "a_b":
        return 0.0
    if isinstance(objective, str) and objective.startswith("mix:"):
        try:
            w = float(objective[4:])
        except ValueError:
            w = math.nan
        if 0.0 <= w <= 1.0:
            return w
    raise InputError(f"oracle objective = {objective!r}: must be v_b, a_b or mix:W with W in "
                     "[0, 1]")
