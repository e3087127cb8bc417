"""The one reader of the tool's own files and of the inputs it parses.

Every file suspensionlab reads back (checkpoints, run-folder JSON, caches, sweep specs,
manifests) or parses for a user (CSV roads, TOML sweep files) goes through
`open_regular_file`, which

- opens with ``O_NONBLOCK``, so that a named pipe never blocks the process (nobody
  has to write into it for the open to return), then refuses anything that is not a
  regular file: a named pipe, a character device (``/dev/zero`` would be read until
  memory runs out), a block device, a socket or a folder, with one line that says
  what the path is and what it must be;
- caps the size: a file larger than `max_bytes` is refused before it is read (its
  size is known from ``fstat``), and `read_regular_file` reads at most `max_bytes` + 1
  bytes, so a file that grows while it is read is refused too.

A missing path stays a `FileNotFoundError` (callers tell "missing" from "damaged":
a checkpoint falls back, a cache recomputes); other refusals are `InputError`.
Symlinks are followed: a user may point an input at a file elsewhere.
"""

from __future__ import annotations

import errno
import json
import os
import stat
from typing import Any, BinaryIO

from .files import kind_of
from .limits import format_bytes
from .schema import depth
from .validation import InputError

__all__ = ["MAX_JSON_BYTES", "MAX_JSON_DEPTH", "MAX_TEXT_BYTES", "open_regular_file",
           "parse_json", "read_json", "read_regular_file", "read_text"]

MAX_JSON_BYTES = 16 * 2**20
"""Largest JSON file of the tool's own that is read (run configs, caches, manifests) [B]."""
MAX_TEXT_BYTES = 1 * 2**20
"""Largest hand-written input file (a TOML sweep file) [B]."""
MAX_JSON_DEPTH = 100
"""Deepest nesting of lists and objects accepted in a JSON file (the tool writes < 10)."""


def _label(path: str | os.PathLike[str], field: str | None) -> str:
    return f"{field} = {os.fspath(path)!r}" if field else os.fspath(path)


def open_regular_file(path: str | os.PathLike[str], what: str, max_bytes: int,
                      field: str | None = None) -> BinaryIO:
    """Open `path` for reading in binary mode if it is a regular file of at most
    `max_bytes` bytes.

    Parameters
    ----------
    path : str or os.PathLike
        The file (symlinks followed).
    what : str
        What the file must be, for the message: ``"a CSV file of distance, height [m]"``.
    max_bytes : int
        Largest size accepted [B].
    field : str, optional
        The option the path came from (``--road``); the message then starts with it.

    Returns
    -------
    BinaryIO
        The open file, binary and buffered (close it, or use ``with``).

    Raises
    ------
    FileNotFoundError
        If the path does not exist (a folder on the way is missing).
    InputError
        For something that is not a regular file, or a file over `max_bytes`.
    OSError
        When the system refuses otherwise (permission denied, I/O error), with the path.
    """
    label = _label(path, field)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(os.fspath(path), flags)
    except FileNotFoundError:
        raise FileNotFoundError(errno.ENOENT, "no such file", os.fspath(path)) from None
    except ValueError as exc:                   # an embedded NUL byte in the name
        raise InputError(f"{label}: not a valid path ({exc}); must be {what}") from None
    except OSError as exc:
        if exc.errno == errno.ENXIO:            # a socket (or a FIFO open for writing only)
            try:
                kind = kind_of(os.stat(os.fspath(path)).st_mode)
            except OSError:
                kind = "a special file"
            raise InputError(f"{label}: is {kind}; must be {what}") from None
        if exc.errno == errno.ENOTDIR:
            raise FileNotFoundError(errno.ENOTDIR, "a file is in the way, not a folder",
                                    os.fspath(path)) from None
        if exc.filename is None:
            exc.filename = os.fspath(path)
        raise
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise InputError(f"{label}: is {kind_of(st.st_mode)}; must be {what}")
        if st.st_size > max_bytes:
            raise InputError(f"{label}: is {format_bytes(st.st_size)}, more than the "
                             f"{format_bytes(max_bytes)} read at most; must be {what}")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)           # a regular file: ordinary reads from here
        return os.fdopen(fd, "rb", closefd=True)
    except BaseException:
        os.close(fd)
        raise


def read_regular_file(path: str | os.PathLike[str], what: str, max_bytes: int,
                      field: str | None = None) -> bytes:
    """The bytes of `path`, checked as `open_regular_file` does; a file that grew past
    `max_bytes` while it was read is an `InputError` too."""
    with open_regular_file(path, what, max_bytes, field) as fh:
        try:
            data = fh.read(max_bytes + 1)
        except OSError as exc:
            if exc.filename is None:
                exc.filename = os.fspath(path)
            raise
    if len(data) > max_bytes:
        raise InputError(f"{_label(path, field)}: grew past {format_bytes(max_bytes)} while "
                         f"it was read; must be {what}")
    return data


def read_text(path: str | os.PathLike[str], what: str, max_bytes: int = MAX_TEXT_BYTES,
              field: str | None = None, encoding: str = "utf-8") -> str:
    """The text of `path` (`read_regular_file`); not `encoding` is an `InputError`
    naming the byte."""
    data = read_regular_file(path, what, max_bytes, field)
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as exc:
        raise InputError(f"{_label(path, field)}: not a UTF-8 text file ({exc.reason} at "
                         f"byte {exc.start}); must be {what}") from None


def read_json(path: str | os.PathLike[str], what: str, max_bytes: int = MAX_JSON_BYTES,
              field: str | None = None) -> Any:
    """The JSON document in `path` (`read_text`); invalid or empty JSON, or JSON nested
    deeper than `MAX_JSON_DEPTH`, is an `InputError` naming the file (and the line and
    column of a syntax error)."""
    return parse_json(read_text(path, what, max_bytes, field), _label(path, field), what)


def parse_json(text: str, source: str, what: str) -> Any:
    """`text` as JSON, with `read_json`'s checks; `source` names it in messages."""
    deep = f"{source}: nested deeper than {MAX_JSON_DEPTH} levels; must be {what}"
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        where = "empty" if not text.strip() else \
            f"not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})"
        raise InputError(f"{source}: {where}; must be {what}") from None
    except RecursionError:
        raise InputError(deep) from None
    if depth(doc) > MAX_JSON_DEPTH:
        raise InputError(deep)
    return doc
