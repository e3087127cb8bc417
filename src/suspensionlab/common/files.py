"""Safe, durable file writes, and output paths checked before any work.

`atomic_write_bytes` writes to what the user named and never replaces it:

- a symlink is resolved (every level) and its final target is written, atomically
  next to it: temp file in the target's folder, fsync, rename over the target,
  fsync of the folder (so that the rename itself survives a power cut);
- a named pipe (FIFO) or a character device (``/dev/stdout``, ``/dev/null``,
  ``/dev/full``) is written directly, and a failed write (``ENOSPC`` from
  ``/dev/full``, ``EPIPE``) raises `OSError`;
- anything else that is not a regular file (a folder, a socket, a block
  device) is refused with an `OSError` (IsADirectoryError) or an `InputError`.

`check_output_file` and `check_output_folder` check a path up front (before a
command computes anything): the path, or the nearest folder that exists above
it, must be something this process can write. They create nothing.

A named pipe is written only when something reads it: `check_output_file` opens its
write end at once (without blocking) and keeps it open for the write, so a pipe with no
reader is refused before any work, and a reader that is there keeps the pipe until the
data arrives (a probe that closed it would end the reader's input). A pipe that was not
checked first gets a bounded wait (`PIPE_WAIT_S`) for its reader, then an error: never a
command that finishes its work and then blocks forever.

`remove_stale_temps` removes the temp files a killed write left behind, and only
those: names of the exact form `atomic_write_bytes` makes for the files a caller
names, regular files only (a user's ``notes.tmp`` or a symlink is never touched).
"""

from __future__ import annotations

import errno
import os
import re
import stat
import tempfile
import time
from collections.abc import Iterable
from pathlib import Path

from .validation import InputError

__all__ = ["atomic_write_bytes", "check_output_file", "check_output_folder", "fsync_dir",
           "kind_of", "real_target", "remove_stale_temps", "temp_pattern"]

PIPE_WAIT_S = 10.0
"""Longest wait for a reader of a named pipe that is written without a check first [s]."""
_pipes: dict[str, int] = {}
"""Write ends of the named pipes `check_output_file` opened, by real path, until written."""
TEMP_SUFFIX = ".tmp"
"""Last part of a temp file's name: ``<target>.<8 random characters>.tmp``."""


def real_target(path: str | os.PathLike[str]) -> Path:
    """`path` with every symlink resolved (also a dangling one: its target is returned)."""
    return Path(os.path.realpath(os.fspath(path)))


def fsync_dir(folder: str | os.PathLike[str]) -> None:
    """fsync a folder, so that a rename or a new entry in it is on disk (POSIX only)."""
    if os.name != "posix":                      # pragma: no cover - Windows has no dir fds
        return
    fd = os.open(os.fspath(folder), os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError as exc:                      # some file systems cannot fsync a folder
        if exc.errno not in (errno.EINVAL, errno.ENOTSUP, errno.EBADF):
            raise
    finally:
        os.close(fd)


def kind_of(mode: int) -> str:
    """What a non-regular file is, for messages: "a folder", "a named pipe", ..."""
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISSOCK, "a socket"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a named pipe"),
                       (stat.S_ISCHR, "a character device")):
        if test(mode):
            return name
    return "a special file"


def _make_parents(folder: Path) -> None:
    """Create `folder` and its parents; a file in the way is ``NotADirectoryError`` naming it."""
    for p in (folder, *folder.parents):
        if p.exists() or p.is_symlink():
            if not p.is_dir():
                raise NotADirectoryError(errno.ENOTDIR, "is a file, not a folder", str(p))
            break
    folder.mkdir(parents=True, exist_ok=True)


def _open_pipe(path: Path, wait_s: float) -> int | None:
    """The write end of the named pipe `path`, waiting up to `wait_s` for a reader; None
    if none came."""
    deadline = time.monotonic() + wait_s
    while True:
        try:
            return os.open(path, os.O_WRONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
        except OSError as exc:
            if exc.errno != errno.ENXIO:        # ENXIO: no process has the pipe open to read
                if exc.filename is None:
                    exc.filename = str(path)
                raise
        if time.monotonic() >= deadline:
            return None
        time.sleep(0.05)


def _write_stream(path: Path, data: bytes) -> None:
    """Write all of `data` to a FIFO or character device; errors are raised, not dropped."""
    st = path.stat()
    if stat.S_ISFIFO(st.st_mode):
        fd = _pipes.pop(str(real_target(path)), None)
        if fd is None:
            fd = _open_pipe(path, PIPE_WAIT_S)
        if fd is None:
            raise OSError(errno.ENXIO, f"a named pipe that nothing read for {PIPE_WAIT_S:g} s; "
                                       "start its reader first", str(path))
        os.set_blocking(fd, True)
    else:
        fd = os.open(path, os.O_WRONLY | getattr(os, "O_CLOEXEC", 0))
    try:
        view = memoryview(data)
        while view:
            n = os.write(fd, view)
            if n <= 0:                          # pragma: no cover - os.write raises instead
                raise OSError(errno.EIO, "write returned 0", str(path))
            view = view[n:]
    except OSError as exc:
        if exc.filename is None:
            exc.filename = str(path)
        raise
    finally:
        os.close(fd)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write `data` to `path`: a crash leaves either the old content or the new one.

    Parameters
    ----------
    path : str or os.PathLike
        A regular file (created if missing, with its folders), a symlink to one
        (the target is updated, the link kept), a named pipe or a character
        device (written directly).

    Returns
    -------
    Path
        `path` as given.

    Raises
    ------
    OSError
        When the file system refuses (not a folder on the way, a folder at
        `path`, full disk, ...); the partial temp file is removed.
    InputError
        For a socket or block device at `path`.
    """
    given = Path(path)
    try:
        st = given.stat()                       # follows symlinks, also /proc's magic links
    except (FileNotFoundError, NotADirectoryError):   # (_make_parents names a file in the way)
        st = None
    if st is not None and not stat.S_ISREG(st.st_mode):
        if stat.S_ISFIFO(st.st_mode) or stat.S_ISCHR(st.st_mode):
            _write_stream(given, data)
            return given
        if stat.S_ISDIR(st.st_mode):
            raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", str(given))
        raise InputError(f"{given}: is {kind_of(st.st_mode)}: must be a regular file, a named "
                         "pipe or a character device")
    target = real_target(given)                 # write next to the file a symlink names
    folder = target.parent
    _make_parents(folder)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=target.name + ".", suffix=TEMP_SUFFIX)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        if st is not None:
            mode = stat.S_IMODE(st.st_mode)     # keep an existing file's permissions
        else:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask               # mkstemp makes 0600; give the usual mode
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    fsync_dir(folder)
    return given


def _nearest_existing(path: Path) -> Path:
    for p in (path, *path.parents):
        if p.exists():
            return p
    return Path(".")                            # pragma: no cover - "/" always exists


def _writable_folder(folder: Path, field: str, value: object, what: str) -> None:
    base = _nearest_existing(folder)
    if not base.is_dir():
        raise InputError(f"{field} = {str(value)!r}: {base} is a file, not a folder; must be "
                         f"{what}")
    if not os.access(base, os.W_OK | os.X_OK):
        raise InputError(f"{field} = {str(value)!r}: folder {base} is not writable; must be "
                         f"{what}")


def _require_path(path: str | os.PathLike[str], field: str, what: str) -> None:
    text = os.fspath(path)
    if not text.strip():
        raise InputError(f"{field} = {text!r}: empty; must be {what}")
    if "\0" in text:
        raise InputError(f"{field} = {text!r}: holds a NUL byte; must be {what}")


def check_output_file(path: str | os.PathLike[str], field: str) -> Path:
    """Raise `InputError` unless `path` can be written as a file (nothing is created).

    Allowed: an existing writable regular file, named pipe with a reader or character
    device (through any symlinks), or a new file whose nearest existing folder is
    writable. A pipe's write end is opened here and kept for `atomic_write_bytes`.
    """
    what = "a file path in a writable folder"
    _require_path(path, field, what)
    given = Path(path)
    try:
        mode = given.stat().st_mode
    except (FileNotFoundError, NotADirectoryError):
        mode = None
    if mode is not None:
        ok = stat.S_ISREG(mode) or stat.S_ISFIFO(mode) or stat.S_ISCHR(mode)
        if not ok:
            raise InputError(f"{field} = {os.fspath(path)!r}: is {kind_of(mode)}; must be {what}")
        if not os.access(given, os.W_OK):
            raise InputError(f"{field} = {os.fspath(path)!r}: the file is not writable; must "
                             f"be {what}")
        if stat.S_ISFIFO(mode):
            key = str(real_target(given))
            if key not in _pipes:
                fd = _open_pipe(given, 0.0)
                if fd is None:
                    raise InputError(f"{field} = {os.fspath(path)!r}: a named pipe that nothing "
                                     "reads; start its reader first (cat PIPE &), or name a "
                                     "file")
                _pipes[key] = fd
        return given
    _writable_folder(real_target(given).parent, field, os.fspath(path), what)
    return given


def check_output_folder(path: str | os.PathLike[str], field: str) -> Path:
    """Raise `InputError` unless `path` is (or can be created as) a writable folder."""
    what = "a folder (existing or new) in a writable place"
    _require_path(path, field, what)
    target = real_target(path)
    if target.exists() and not target.is_dir():
        raise InputError(f"{field} = {os.fspath(path)!r}: is a file, not a folder; must be "
                         f"{what}")
    _writable_folder(target, field, os.fspath(path), what)
    return Path(path)


def temp_pattern(target: str) -> re.Pattern[str]:
    """The names of `atomic_write_bytes`'s temp files for a file named `target`:
    ``<target>.`` + the 8 characters `tempfile.mkstemp` draws + ``.tmp``."""
    return re.compile(re.escape(target) + r"\.[a-z0-9_]{8}" + re.escape(TEMP_SUFFIX))


def remove_stale_temps(folder: str | os.PathLike[str], targets: Iterable[str],
                       exact: Iterable[str] = ()) -> list[str]:
    """Remove from `folder` the temp files left by writes of `targets` that were killed.

    Parameters
    ----------
    folder : path
        The folder (a run folder, held under its lock so that no write is under way).
    targets : iterable of str
        Names of the files the tool writes there (``checkpoint.pt``, ``log.csv``): their
        temp files (`temp_pattern`) are removed.
    exact : iterable of str
        Further temp names of the tool's own, removed as named.

    Returns
    -------
    list of str
        The names removed. Anything else, a symlink or a folder of a matching name
        included, is left as it is.
    """
    patterns = [temp_pattern(t) for t in targets]
    exact = set(exact)
    removed = []
    for entry in os.scandir(folder):
        if not (entry.name in exact or any(p.fullmatch(entry.name) for p in patterns)):
            continue
        if not entry.is_file(follow_symlinks=False):
            continue
        try:
            os.unlink(entry.path)
        except FileNotFoundError:
            continue
        removed.append(entry.name)
    return sorted(removed)
