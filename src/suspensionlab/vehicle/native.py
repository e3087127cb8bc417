"""The native vehicle models by name (``--vehicle``): for `registry` and the FMU maps."""

from __future__ import annotations

from .corner_car import FullCar, HalfCar
from .model import QuarterCar

VEHICLES: dict[str, type] = {"quarter": QuarterCar, "half": HalfCar, "full": FullCar}
"""Vehicle names (``--vehicle``) → model class (default parameters)."""
