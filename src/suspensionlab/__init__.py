"""suspensionlab: vehicle active-suspension control research.

Quarter-car physics validated against reference solutions, ISO 8608 roads,
classic and learned controllers behind one interface, the seed paper's
evaluation protocol plus the field's comfort and safety metrics.

Importing the package imports none of gymnasium, numba, scipy, torch or matplotlib: it
registers the Gymnasium ids when Gymnasium is imported (`envs.registration`), and every
public name is imported on first use, so that the command line starts fast.
"""

from __future__ import annotations

import importlib
from typing import Any

from ._version import __version__  # noqa: F401  (public)
from .common import kernel_cache
from .envs.registration import register_when_imported

kernel_cache.configure()       # before any kernel module imports numba (common/kernel_cache.py)

register_when_imported()

_PUBLIC: dict[str, str] = {
    "CONTROLLER_NAMES": "controllers",
    "ClippedLQR": "controllers",
    "Controller": "controllers",
    "Passive": "controllers",
    "ReplayController": "controllers",
    "SB3Policy": "controllers",
    "Skyhook": "controllers",
    "SkyhookStiffness": "controllers",
    "make_controller": "controllers",
    "MLPPolicy": "controllers.policy",
    "load_policy": "controllers.policy",
    "EnvConfig": "envs",
    "SuspensionEnv": "envs",
    "SuspensionVectorEnv": "envs",
    "evaluate": "evaluation",
    "compare": "evaluation.compare",
    "scenarios": "evaluation",
    "RoadProfile": "roads",
    "iso8608_road": "roads",
    "paper_hump_road": "roads",
    "paper_iso_road": "roads",
    "Rollout": "rollout",
    "SimulationRecord": "rollout",
    "simulate": "rollout",
    "PAPER": "vehicle",
    "QuarterCar": "vehicle",
    "QuarterCarParams": "vehicle",
    "VehicleModel": "vehicle",
    "HalfCar": "vehicle.corner_car",
    "FullCar": "vehicle.corner_car",
    "make_vehicle": "vehicle.registry",
    "state_space": "vehicle",
    "step": "vehicle",
}
"""Public name → the subpackage (relative) that defines it."""

__all__ = sorted([*_PUBLIC, "__version__", "envs"])


def __getattr__(name: str) -> Any:
    if name == "envs":
        return importlib.import_module(".envs", __name__)
    if name in ("QuarterCarEnv", "QuarterCarVectorEnv"):    # deprecated: envs.DEPRECATED
        import warnings

        envs = importlib.import_module(".envs", __name__)
        warnings.warn(f"suspensionlab.{name} is deprecated: it is {envs.DEPRECATED[name]} "
                      "(the same class, for every vehicle)", DeprecationWarning, stacklevel=2)
        value = getattr(envs, envs.DEPRECATED[name])
        globals()[name] = value
        return value
    if name in _PUBLIC:
        value = getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'suspensionlab' has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
