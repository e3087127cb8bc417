"""The road-aware optimum (best found): a differentiable quarter car and the optimisers.

`dynamics` is the quarter car in torch and numpy (equal to `vehicle.quarter_car.step`
to rounding, with exact gradients of the discrete RK4, true-time ẍ_b included);
`lbfgs` (box-bounded L-BFGS-B, the default) and `optimize` (Adam) find, for each road
known in advance, the (k_a, c_a) sequence minimising a comfort objective; `cache`
de-duplicates roads and keeps results in a cache folder (by default the user's,
`default_cache_dir`). Replay the sequences with `controllers.ReplayController` in
`simulation.simulate`.
"""

from .cache import cache_key, default_cache_dir, oracle_sequences
from .dynamics import QuarterCarRollout, internal_steps, rollout, step
from .optimize import OBJECTIVES, OracleConfig, OracleResult, optimize_sequences, parse_objective

__all__ = [
    "OBJECTIVES",
    "OracleConfig",
    "OracleResult",
    "QuarterCarRollout",
    "cache_key",
    "default_cache_dir",
    "internal_steps",
    "optimize_sequences",
    "oracle_sequences",
    "parse_objective",
    "rollout",
    "step",
]
