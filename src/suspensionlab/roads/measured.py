"""Measured road profiles from CSV files.

Format: comma-separated, one sample per line, distance [m] then height [m].
A header row is optional; if present it must name the columns ``distance``
and ``height`` (any order, case-insensitive, a unit suffix such as
``distance [m]`` or ``height (m)`` allowed, other columns ignored). Blank
lines and lines starting with ``#`` are skipped. Distances must be strictly
increasing and within ±`MAX_ABS_DISTANCE`; heights within ±`MAX_ABS_HEIGHT`
(a profile's height about its reference line: a height of 1e300 m is a broken
file, not a road); at least two samples.

Every problem with the content raises `InputError` (a ValueError) naming the
file and the line, e.g. ``road.csv line 7: distance 3.2 is not greater than
the previous 3.4``. The file is read by `common.reading`: a named pipe, a device
(``/dev/zero``) or a folder is refused at once, and so is a file over
`MAX_FILE_BYTES`.
"""

from __future__ import annotations

import csv
import errno
import math
import os
import re
from pathlib import Path

import numpy as np

from ..common.reading import read_regular_file
from ..common.validation import InputError
from .profile import RoadProfile

COLUMNS = ("distance", "height")
"""Required columns, in the order of a file without a header."""
MAX_ABS_HEIGHT = 100.0
"""Largest |height| accepted [m]; measured road profiles vary by centimetres to metres."""
MAX_ABS_DISTANCE = 1e7
"""Largest |distance| accepted [m] (10 000 km)."""
MAX_FILE_BYTES = 256 * 2**20
"""Largest CSV file read [B] (some 10 million samples)."""
_LIMITS = {"distance": MAX_ABS_DISTANCE, "height": MAX_ABS_HEIGHT}
_UNIT = re.compile(r"\s*[\[(].*[\])]\s*$")


def _number(field: str) -> float | None:
    try:
        return float(field)
    except ValueError:
        return None


def _header_columns(row: list[str], where: str) -> tuple[int, int]:
    names = [_UNIT.sub("", f).strip().lower() for f in row]
    missing = [c for c in COLUMNS if c not in names]
    if missing:
        raise InputError(f"{where}: header {','.join(row)!r} has no column "
                         f"{' or '.join(repr(m) for m in missing)}; must name "
                         f"'distance' and 'height'")
    return names.index("distance"), names.index("height")


def _read_text(path: Path, label: str) -> str:
    try:
        data = read_regular_file(path, "a CSV file of distance, height [m]", MAX_FILE_BYTES)
    except FileNotFoundError:
        raise FileNotFoundError(errno.ENOENT, "road profile file not found", label) from None
    except OSError as e:
        raise InputError(f"{label}: cannot be read ({e.strerror or e})") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise InputError(f"{label}: not a UTF-8 text file ({e.reason} at byte {e.start})"
                         ) from None


def load_csv(path: str | os.PathLike[str]) -> RoadProfile:
    """Load a measured profile (distance [m], height [m]) from a CSV file.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    RoadProfile
        Named ``"csv:<file name>"``.

    Raises
    ------
    FileNotFoundError
        If `path` does not exist (the message holds the path).
    InputError
        For an unreadable file or bad content, naming the file and line.
    """
    label = os.fspath(path)
    text = _read_text(Path(path), label)
    columns: tuple[int, int] | None = None
    width = 0
    distance: list[float] = []
    height: list[float] = []
    previous = ""
    lines = text.splitlines()
    for line_no, row in enumerate(csv.reader(lines), start=1):
        fields = [f.strip() for f in row]
        if not any(fields) or fields[0].startswith("#"):
            continue
        where = f"{label} line {line_no}"
        if columns is None:
            if all(_number(f) is None for f in fields):
                columns, width = _header_columns(fields, where), len(fields)
                continue
            columns, width = (0, 1), 2
        if len(fields) != width:
            raise InputError(f"{where}: expected {width} columns"
                             f"{' (distance, height)' if width == 2 else ''}, "
                             f"got {len(fields)}")
        values = []
        for name, col in zip(COLUMNS, columns, strict=True):
            v = _number(fields[col])
            if v is None:
                raise InputError(f"{where}: {name} {fields[col]!r} is not a number")
            if not math.isfinite(v):
                raise InputError(f"{where}: {name} {fields[col]} is not a finite number")
            if abs(v) > _LIMITS[name]:
                raise InputError(f"{where}: {name} {fields[col]} is out of range; must be "
                                 f"within ±{_LIMITS[name]:g} m")
            values.append(v)
        d, z = values
        if distance and d <= distance[-1]:
            raise InputError(f"{where}: distance {fields[columns[0]]} is not greater than "
                             f"the previous {previous}")
        previous = fields[columns[0]]
        distance.append(d)
        height.append(z)
    if len(distance) < 2:
        got = "no data rows" if not distance else "only 1 data row"
        raise InputError(f"{label}: {got}; need at least 2 rows of distance, height [m]")
    return RoadProfile(np.array(distance), np.array(height), name=f"csv:{Path(path).name}")
