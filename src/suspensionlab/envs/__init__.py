"""Gymnasium environments for active suspension: a single env and a natively batched vector env.

Importing this package (or ``suspensionlab``) registers the ids of `ENV_IDS`
(``suspensionlab/QuarterCar-v0``: ISO 8608 roads, 20 m/s; ``suspensionlab/QuarterCarPaper-v0``:
the seed's set-up; ``suspensionlab/HalfCar-v1`` and ``suspensionlab/FullCar-v1``) with
Gymnasium, at once if Gymnasium is imported, else when it is
(`registration.register_when_imported`: no Gymnasium import of its own); `gymnasium.make`
on an id returns a `SuspensionEnv`, `gymnasium.make_vec` a `SuspensionVectorEnv`.

`QuarterCarEnv` and `QuarterCarVectorEnv`, the classes' names from before the half and full
car, are deprecated aliases (`DEPRECATED`): the same classes, with a DeprecationWarning at
the first use of the old name.
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any

from .registration import ENV_IDS, register_envs, register_when_imported  # noqa: F401  (public)

register_when_imported()

_PUBLIC: dict[str, str] = {
    "ISO_ENV": "config", "PAPER_ENV": "config", "PRESETS": "config", "EnvConfig": "config",
    "resolve_config": "config",
    "SuspensionEnv": "suspension_env",
    "SuspensionVectorEnv": "vector_env",
    "REWARDS": "..rollout.rewards", "RewardConfig": "..rollout.rewards",
    "RewardWeights": "..rollout.rewards",
    "StepOutputs": "..rollout.rewards", "WkFilter": "..rollout.rewards",
    "acceleration_reward": "..rollout.rewards", "comfort_reward": "..rollout.rewards",
    "compute_reward": "..rollout.rewards", "paper_reward": "..rollout.rewards",
    "velocity_acceleration_reward": "..rollout.rewards",
}
"""Public name → module (relative to this package) that defines it, imported on first use so
that importing the package stays cheap."""

DEPRECATED: dict[str, str] = {"QuarterCarEnv": "SuspensionEnv",
                              "QuarterCarVectorEnv": "SuspensionVectorEnv"}
"""Deprecated name → the current name of the same class."""

__all__ = sorted([*_PUBLIC, "ENV_IDS", "register_envs", "register_when_imported"])


def __getattr__(name: str) -> Any:
    if name in DEPRECATED:
        new = DEPRECATED[name]
        warnings.warn(f"suspensionlab.envs.{name} is deprecated: it is {new} (the same class, "
                      "for every vehicle)", DeprecationWarning, stacklevel=2)
        value = __getattr__(new)
        globals()[name] = value                     # warned once; the same class after
        return value
    if name in _PUBLIC:
        module = _PUBLIC[name]
        module = module if module.startswith("..") else "." + module
        value = getattr(importlib.import_module(module, __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
