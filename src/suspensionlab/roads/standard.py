"""The standard protocol's road mix, defined once: the evaluation's scenarios
(`evaluation.protocols.standard_scenarios`) and the car trainer's training roads
(`agents.apg.cars`) both read it.

ISO 8608 classes A–E at 10, 20 and 30 m/s on 200 m two-track roads, and the seed's hump and
multi-hump driven at 5 m/s.
"""

from __future__ import annotations

from .paper import PAPER_SPEED, paper_hump_road
from .profile import RoadProfile

STANDARD_CLASSES = ("A", "B", "C", "D", "E")
"""ISO 8608 classes of the standard protocol's random roads."""
STANDARD_SPEEDS = (10.0, 20.0, 30.0)
"""Speeds of the standard protocol's ISO cells [m/s]."""
STANDARD_LENGTH = 200.0
"""Length of the standard protocol's ISO roads [m]."""
STANDARD_DX = 0.01
"""Spatial step of the standard protocol's ISO roads [m]."""
STANDARD_HUMP_SPEED = 5.0
"""Speed of the standard protocol's hump scenarios [m/s]."""


def hump_at(starts: tuple[float, ...], speed: float, name: str) -> RoadProfile:
    """The seed's hump road with humps at times `starts` [s] (`paper_hump_road`, on its
    1 m/s grid) stretched in space so that at `speed` [m/s] it gives the same x_r(t)."""
    road = paper_hump_road(starts)
    return RoadProfile(road.distance * (speed / PAPER_SPEED), road.height, name=name)
