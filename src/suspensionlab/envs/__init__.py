"""Gymnasium environments for active suspension: a single env and a natively batched vector env.

Importing this package (or ``suspensionlab``) registers the ids of `ENV_IDS`
(``suspensionlab/QuarterCar-v0``: ISO 8608 roads, 20 m/s; ``suspensionlab/QuarterCarPaper-v0``:
the seed's set-up; the half and full car) with Gymnasium, at once if Gymnasium is imported,
else when it is (`registration.register_when_imported`: no Gymnasium import of its own);
`gymnasium.make_vec` on an id returns a `QuarterCarVectorEnv`.
"""

from __future__ import annotations

import importlib
from typing import Any

from .registration import ENV_IDS, register_envs, register_when_imported  # noqa: F401  (public)

register_when_imported()

_PUBLIC: dict[str, str] = {
    "ISO_ENV": "config", "PAPER_ENV": "config", "PRESETS": "config", "EnvConfig": "config",
    "resolve_config": "config",
    "QuarterCarEnv": "quarter_car_env",
    "QuarterCarVectorEnv": "vector_env",
    "REWARDS": "..rollout.rewards", "RewardConfig": "..rollout.rewards",
    "StepOutputs": "..rollout.rewards", "WkFilter": "..rollout.rewards",
    "acceleration_reward": "..rollout.rewards", "comfort_reward": "..rollout.rewards",
    "compute_reward": "..rollout.rewards", "paper_reward": "..rollout.rewards",
    "velocity_acceleration_reward": "..rollout.rewards",
}
"""Public name → module (relative to this package) that defines it, imported on first use so
that importing the package stays cheap."""

__all__ = sorted([*_PUBLIC, "ENV_IDS", "register_envs", "register_when_imported"])


def __getattr__(name: str) -> Any:
    if name in _PUBLIC:
        module = _PUBLIC[name]
        module = module if module.startswith("..") else "." + module
        value = getattr(importlib.import_module(module, __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
