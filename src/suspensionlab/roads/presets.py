"""Road specs: one short string names a road (CLI ``--road``, configs).

======================  ====================================================
spec                    road
======================  ====================================================
``iso:C``               ISO 8608 class A–H (geometric mean; or ``iso:<G_d(n0)
                        in m³>``), `iso8608_road` over the requested length
``paper:E``             the seed's generator, classes A–F (upper bounds), 10 m
``hump``                the seed's single hump (`paper_hump_road`)
``multihump``           the seed's five humps at 1, 2, 3, 4, 5 s
``bump``                `events.bump` with its defaults
``pothole``             `events.pothole` with its defaults
``step``                `events.step` with its defaults
``csv:PATH``            a measured profile, `measured.load_csv`
``iso2:C``              two tracks 1.4 m apart, ISO 8608 class A–H each, with
                        the isotropic coherence (`two_track.iso8608_two_track`)
``bump-left``           `events.bump` under the left wheels only (roll input);
``pothole-left``        likewise a pothole on the left track
======================  ====================================================

The paper's roads (``paper:*``, ``hump``, ``multihump``) are defined on its
1 m/s, 0.01 s grid; `is_paper_spec` tells them apart.
"""

from __future__ import annotations

import numpy as np

from ..common.limits import require_memory
from ..common.validation import InputError, require, require_positive
from . import events
from .iso8608 import IsoLines, gd_n0_of, iso8608_road
from .measured import load_csv
from .paper import MULTIHUMP_STARTS, paper_class_key, paper_hump_road, paper_iso_road
from .profile import RoadProfile
from .two_track import TwoTrackLines, TwoTrackRoad, iso8608_two_track

SPECS = ("iso:A..iso:H", "paper:A..paper:F", "hump", "multihump", "bump", "pothole", "step",
         "csv:PATH", "iso2:A..iso2:H", "bump-left", "pothole-left")
"""The accepted spec forms, for help texts and error messages."""
PAPER_KINDS = ("paper", "hump", "multihump")
"""Spec kinds defined on the paper's 1 m/s time grid."""
_EVENT_LENGTHS = {"bump": events.BUMP_LENGTH, "pothole": events.POTHOLE_LENGTH,
                  "step": events.STEP_RISE}
TWO_TRACK_WIDTH = 1.4
"""Distance between the two wheel paths of ``iso2:*`` roads [m] (a passenger car's track)."""


def _split(spec: str) -> tuple[str, str | None]:
    if not isinstance(spec, str):
        raise InputError(f"road spec = {spec!r}: must be a string, one of {', '.join(SPECS)}")
    kind, sep, arg = spec.strip().partition(":")
    return kind.strip().lower(), (arg.strip() if sep else None)


def is_paper_spec(spec: str) -> bool:
    """True for ``paper:*``, ``hump`` and ``multihump`` (roads on the paper's 1 m/s grid)."""
    return _split(spec)[0] in PAPER_KINDS


def paper_spec_class(spec: str) -> str | None:
    """The class letter of a ``paper:<class>`` spec (validated), None for any other spec."""
    kind, arg = _split(spec)
    if kind != "paper" or arg is None:
        return None
    return paper_class_key(arg)


def _require_road_memory(length: float) -> None:
    """Refuse a generated road too long for memory (~8 float64 per 0.05 m sample)."""
    require_memory(8.0 * 8.0 * length / 0.05, f"road length = {length:g} m")


def iso_lines(road_class: str | float, length: float) -> IsoLines:
    """The batched generator (`IsoLines`) of the roads ``road_from_spec("iso:<class>", rng,
    length)`` draws, after the same memory check."""
    require_positive(length, "length")
    _require_road_memory(length)
    return IsoLines(road_class, length)


def iso_spec_class(spec: str) -> str | float | None:
    """The class (letter or G_d(n0) [m³], validated) of an ``iso:<class>`` spec, None for any
    other spec; ``road_from_spec(spec, rng, length)`` is then ``iso8608_road(class, length,
    rng)``."""
    kind, arg = _split(spec)
    if kind != "iso" or not arg:
        return None
    road_class = _class_or_number(arg)
    gd_n0_of(road_class)
    return road_class


def iso2_spec_class(spec: str) -> str | float | None:
    """The class (letter or G_d(n0) [m³], validated) of an ``iso2:<class>`` spec, None for
    any other spec; ``road_from_spec(spec, rng, length)`` is then ``iso8608_two_track(class,
    length, rng, track=TWO_TRACK_WIDTH)``."""
    kind, arg = _split(spec)
    if kind != "iso2" or not arg:
        return None
    road_class = _class_or_number(arg)
    gd_n0_of(road_class)
    return road_class


def _require_two_track_memory(length: float) -> None:
    require_memory(2 * 8.0 * 8.0 * length / 0.05, f"road length = {length:g} m")


def two_track_lines(road_class: str | float, length: float) -> TwoTrackLines:
    """The batched generator (`TwoTrackLines`) of the roads ``road_from_spec("iso2:<class>",
    rng, length)`` draws, after the same memory check."""
    require_positive(length, "length")
    _require_two_track_memory(length)
    return TwoTrackLines(road_class, length, track=TWO_TRACK_WIDTH)


def road_from_spec(spec: str, rng: np.random.Generator, length: float = 200.0
                   ) -> RoadProfile | TwoTrackRoad:
    """The road a spec names (see the module docstring).

    Parameters
    ----------
    spec : str
    rng : numpy.random.Generator
        Draws the random roads (``iso:*``, ``paper:*``); unused otherwise.
    length : float, [m]
        Length of ``iso:*`` roads; event roads run out to at least this
        length. The paper's roads and CSV profiles keep their own length.

    Raises
    ------
    InputError
        For an unknown spec, a bad class or a bad CSV file (FileNotFoundError
        if the CSV file does not exist).
    """
    kind, arg = _split(spec)
    require_positive(length, "length")
    unknown = InputError(f"road spec = {spec!r}: must be one of {', '.join(SPECS)}")
    if kind == "iso2" and arg:
        require(isinstance(rng, np.random.Generator), "rng", type(rng).__name__,
                "a numpy.random.Generator")
        _require_two_track_memory(length)
        return iso8608_two_track(_class_or_number(arg), length, rng, track=TWO_TRACK_WIDTH)
    if kind in ("bump-left", "pothole-left") and arg is None:
        one = road_from_spec(kind.split("-")[0], rng, length)
        flat = RoadProfile(one.distance, np.zeros_like(one.height), name="flat")
        return TwoTrackRoad(one, flat, name=kind)
    needs_arg = kind in ("iso", "paper", "csv")
    if kind not in ("iso", "paper", "csv", "hump", "multihump", *_EVENT_LENGTHS) or (
            needs_arg != (arg is not None)) or (needs_arg and not arg):
        raise unknown
    if kind in ("iso", "paper"):
        require(isinstance(rng, np.random.Generator), "rng", type(rng).__name__,
                "a numpy.random.Generator")
    if kind == "iso" or kind in _EVENT_LENGTHS:
        _require_road_memory(length)
    if kind == "iso":
        return iso8608_road(_class_or_number(arg), length, rng)
    if kind == "paper":
        return paper_iso_road(arg, rng)
    if kind == "csv":
        return load_csv(arg)
    if kind == "hump":
        return paper_hump_road()
    if kind == "multihump":
        return paper_hump_road(MULTIHUMP_STARTS)
    run_out = max(0.0, length - events.DEFAULT_LEAD_IN - _EVENT_LENGTHS[kind])
    return getattr(events, kind)(run_out=run_out)


def _class_or_number(arg: str) -> str | float:
    try:
        return float(arg)
    except ValueError:
        return arg
