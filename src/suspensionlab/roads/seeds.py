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


def evaluation_seeds(n: int, offset: int = 0) -> list[int]:
    """Seeds of the first n evaluation roads of a scenario (offset separates scenarios)."""
    return [EVALUATION_SEED_BASE + offset + i for i in range(n)]


def tuning_seeds(n: int) -> list[int]:
    """Seeds of the first n tuning roads for classic controllers."""
    return [TUNING_SEED_BASE + i for i in range(n)]
