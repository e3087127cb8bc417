"""Fixed road seeds of the evaluation protocols, disjoint from training and validation.

Training roads come from the trainer's own seeded stream (the run seed, small
integers); validation and evaluation roads are each drawn from
``numpy.random.default_rng(seed)`` with the seeds below, so the three sets never
share a stream.
"""

from __future__ import annotations

VALIDATION_SEED_BASE = 1_000_000
"""Road i of the validation set uses seed VALIDATION_SEED_BASE + i."""
EVALUATION_SEED_BASE = 2_000_000
"""Road i of an evaluation scenario uses seed EVALUATION_SEED_BASE + offset + i."""
TUNING_SEED_BASE = 3_000_000
"""Roads on which the classic controllers' gains are tuned (training roads, never evaluation)."""


MAX_VALIDATION_ROADS = EVALUATION_SEED_BASE - VALIDATION_SEED_BASE
"""Most validation roads: more would reach the evaluation seeds."""


def validation_seeds(n: int) -> list[int]:
    """Seeds of the first n validation roads."""
    return [VALIDATION_SEED_BASE + i for i in range(n)]


def evaluation_seeds(n: int, offset: int = 0, base: int = EVALUATION_SEED_BASE) -> list[int]:
    """Seeds of the first n evaluation roads of a scenario (offset separates scenarios) in
    the road set that starts at `base` (`road_set_base`)."""
    return [base + offset + i for i in range(n)]


def tuning_seeds(n: int) -> list[int]:
    """Seeds of the first n tuning roads for classic controllers."""
    return [TUNING_SEED_BASE + i for i in range(n)]


ROAD_SET_SPAN = 1_000_000
"""Seeds one road set may use from its base: a protocol's offsets (at most 104 000) plus K
(at most 1000) stay well inside it."""
ROAD_SETS = {"test": EVALUATION_SEED_BASE,
             **{f"fresh-{i}": 5_000_000 + ROAD_SET_SPAN * (i - 1) for i in range(1, 5)}}
"""Named road sets of the evaluation protocols, by their seed base: ``test`` the
protocols' own (every table in the docs unless it says otherwise), ``fresh-1`` … ``fresh-4``
four held-out sets that no training, tuning, validation or model selection uses."""
RESERVED = ((0, VALIDATION_SEED_BASE + ROAD_SET_SPAN), (TUNING_SEED_BASE,
                                                        TUNING_SEED_BASE + ROAD_SET_SPAN))
"""Seed ranges [start, stop) of training, validation and tuning roads: a road set's base
there would evaluate on roads a trainer or a tuner may have seen."""


def road_set_base(spec: str | int, field: str = "roads") -> int:
    """The seed base of a road set: a name of `ROAD_SETS`, or a seed base (an integer, or
    its digits) whose span lies outside `RESERVED` and below 2**63; a refusal names `field`.

    Raises
    ------
    InputError
        For an unknown name, or a base whose seeds reach a reserved range.
    """
    from ..common.validation import InputError

    text = str(spec).strip()
    if text in ROAD_SETS:
        return ROAD_SETS[text]
    if not text.isdigit():
        raise InputError(f"{field} = {spec!r}: must be one of {', '.join(ROAD_SETS)} or a "
                         "seed base (a non-negative integer)")
    base = int(text)
    for lo, hi in RESERVED:
        if base < hi and lo < base + ROAD_SET_SPAN:
            raise InputError(f"{field} = {spec!r}: seeds {base}…{base + ROAD_SET_SPAN - 1} "
                             f"reach the training, validation or tuning seeds [{lo}, {hi}): "
                             f"use a base >= {hi} or a name ({', '.join(ROAD_SETS)})")
    if base + ROAD_SET_SPAN > 2**63 - 1:
        raise InputError(f"{field} = {spec!r}: must be at most {2**63 - 1 - ROAD_SET_SPAN}")
    return base
