"""Road inputs (numpy): ISO 8608 random roads, events, measured profiles, the paper preset.

A road is a `RoadProfile` (distance, height); `RoadProfile.sample` reads it at
a vehicle speed. `road_from_spec` builds any of them from a short string.
"""

from ..common.lazy import lazy_exports

_PUBLIC: dict[str, str] = {
    **dict.fromkeys(("bump", "pothole", "step"), "events"),
    **dict.fromkeys(("class_of_gd_n0", "fit_gd_n0", "iso_class", "welch_psd"), "fit"),
    **dict.fromkeys(("DEFAULT_BAND", "ISO_CLASSES", "N0", "WAVINESS", "class_bounds",
                     "gd_n0_of", "harmonic_heights", "harmonic_heights_on_grid",
                     "iso8608_road", "psd"), "iso8608"),
    "load_csv": "measured",
    **dict.fromkeys(("HUMP_HEIGHT", "MULTIHUMP_STARTS", "PAPER_CLASSES", "PAPER_DT",
                     "PAPER_SPEED", "PAPER_STEPS", "hump_height", "paper_hump_road",
                     "paper_iso_road"), "paper"),
    **dict.fromkeys(("SPECS", "is_paper_spec", "road_from_spec"), "presets"),
    "RoadProfile": "profile",
}
"""Public name → the module of this package that defines it, imported on first use (the
ISO generator's numba and the two-track road's scipy only when a road needs them)."""

__getattr__, __dir__ = lazy_exports(__name__, _PUBLIC)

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
