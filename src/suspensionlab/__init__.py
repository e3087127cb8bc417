"""suspensionlab: vehicle active-suspension control research.

Quarter-car physics validated against reference solutions, ISO 8608 roads,
classic and learned controllers behind one interface, the seed paper's
evaluation protocol plus the field's comfort and safety metrics.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .controllers import Controller, Passive  # noqa: E402
from .roads import RoadProfile, paper_hump_road, paper_iso_road  # noqa: E402
from .simulation import SimulationRecord, simulate  # noqa: E402
from .vehicle import PAPER, QuarterCar, QuarterCarParams, state_space, step  # noqa: E402

__all__ = [
    "PAPER",
    "Controller",
    "Passive",
    "QuarterCar",
    "QuarterCarParams",
    "RoadProfile",
    "SimulationRecord",
    "__version__",
    "paper_hump_road",
    "paper_iso_road",
    "simulate",
    "state_space",
    "step",
]
