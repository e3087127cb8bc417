"""Road inputs (numpy): ISO 8608 random roads, events, measured profiles, the paper preset.

A road is a `RoadProfile` (distance, height); `RoadProfile.sample` reads it at
a vehicle speed. `road_from_spec` builds any of them from a short string.
"""

from .events import bump, pothole, step
from .fit import class_of_gd_n0, fit_gd_n0, iso_class, welch_psd
from .iso8608 import (
    DEFAULT_BAND,
    ISO_CLASSES,
    N0,
    WAVINESS,
    class_bounds,
    gd_n0_of,
    harmonic_heights,
    harmonic_heights_on_grid,
    iso8608_road,
    psd,
)
from .measured import load_csv
from .paper import (
    HUMP_HEIGHT,
    MULTIHUMP_STARTS,
    PAPER_CLASSES,
    PAPER_DT,
    PAPER_SPEED,
    PAPER_STEPS,
    hump_height,
    paper_hump_road,
    paper_iso_road,
)
from .presets import SPECS, is_paper_spec, road_from_spec
from .profile import RoadProfile

__all__ = [
    "DEFAULT_BAND",
    "HUMP_HEIGHT",
    "ISO_CLASSES",
    "MULTIHUMP_STARTS",
    "N0",
    "PAPER_CLASSES",
    "PAPER_DT",
    "PAPER_SPEED",
    "PAPER_STEPS",
    "SPECS",
    "WAVINESS",
    "RoadProfile",
    "bump",
    "class_bounds",
    "class_of_gd_n0",
    "fit_gd_n0",
    "gd_n0_of",
    "harmonic_heights",
    "harmonic_heights_on_grid",
    "hump_height",
    "is_paper_spec",
    "iso8608_road",
    "iso_class",
    "load_csv",
    "paper_hump_road",
    "paper_iso_road",
    "pothole",
    "psd",
    "road_from_spec",
    "step",
    "welch_psd",
]
