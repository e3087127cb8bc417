"""suspensionlab: vehicle active-suspension control research.

Quarter-car physics validated against reference solutions, ISO 8608 roads,
classic and learned controllers behind one interface, the seed paper's
evaluation protocol plus the field's comfort and safety metrics.
"""

from __future__ import annotations

__version__ = "0.1.0"

from . import envs  # noqa: E402  (registers the Gymnasium ids)
from .controllers import (  # noqa: E402
    CONTROLLER_NAMES,
    ClippedLQR,
    Controller,
    Passive,
    ReplayController,
    SB3Policy,
    Skyhook,
    SkyhookStiffness,
    make_controller,
)
from .controllers.policy import MLPPolicy, load_policy  # noqa: E402
from .envs import EnvConfig, QuarterCarEnv, QuarterCarVectorEnv  # noqa: E402
from .evaluation import evaluate, scenarios  # noqa: E402
from .roads import RoadProfile, iso8608_road, paper_hump_road, paper_iso_road  # noqa: E402
from .simulation import SimulationRecord, simulate  # noqa: E402
from .vehicle import PAPER, QuarterCar, QuarterCarParams, state_space, step  # noqa: E402

__all__ = [
    "CONTROLLER_NAMES",
    "PAPER",
    "ClippedLQR",
    "Controller",
    "EnvConfig",
    "MLPPolicy",
    "Passive",
    "QuarterCar",
    "QuarterCarEnv",
    "QuarterCarParams",
    "QuarterCarVectorEnv",
    "ReplayController",
    "RoadProfile",
    "SB3Policy",
    "SimulationRecord",
    "Skyhook",
    "SkyhookStiffness",
    "__version__",
    "envs",
    "evaluate",
    "iso8608_road",
    "load_policy",
    "make_controller",
    "paper_hump_road",
    "paper_iso_road",
    "scenarios",
    "simulate",
    "state_space",
    "step",
]
