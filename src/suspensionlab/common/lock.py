"""One writer per run folder: an exclusive lock file, held for the run.

`RunLock(folder)` claims ``folder/.lock`` atomically: the file is opened (created
if missing) and locked with ``flock(LOCK_EX | LOCK_NB)``, which the kernel grants
to one open file at a time and releases when its holder exits, even by
SIGKILL; the file itself is removed by `release` (or at interpreter exit). The
holder writes its pid, host, start time and command line into the file; a
second claimant that finds the lock taken raises `InputError` at once,
naming that holder. A lock file left by a holder that died (the lock is free
but the file still names it) is *stale*: it is taken over, and the takeover is
reported (`RunLock.stale`: the dead holder's pid, host and start), with the
pid's liveness checked when the host is this one.

Locks are re-entrant within a process (the trainer takes the lock that the
``train`` command already holds), counted per folder. On release the file is
removed. After each claim the file's inode is compared with the path's, so a
claimant that opened a file that its holder removed meanwhile tries again.

The lock file is a control file of the tool's own and is never followed: it is
opened with ``O_NOFOLLOW``, and a ``.lock`` that is a symlink, a hard link to
another name, a named pipe or a folder is refused with an `InputError` (nothing is
written through it, nothing removed). The release removes the path only while it
still is the file that was locked.
"""

from __future__ import annotations

import atexit
import datetime
import errno
import json
import os
import socket
import stat
import sys
import threading
from pathlib import Path

from .files import kind_of
from .validation import InputError

try:
    import fcntl
except ImportError:                             # pragma: no cover - not POSIX
    fcntl = None

LOCK_NAME = ".lock"
"""Name of the lock file inside the folder."""

_held: dict[Path, list] = {}                    # folder → [fd, count]
_guard = threading.Lock()


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:                     # exists, owned by someone else
        return True
    return True


def _holder_text(info: dict) -> str:
    return (f"pid {info.get('pid', '?')} on host {info.get('host', '?')}, started "
            f"{info.get('started', '?')}" + (f" ({info['command']})" if info.get("command")
                                             else ""))


def _read_info(fd: int) -> dict:
    try:
        raw = os.pread(fd, 65536, 0)
        info = json.loads(raw.decode("utf-8", "replace")) if raw.strip() else {}
    except (OSError, ValueError):
        return {"pid": "?", "host": "?", "started": "?"}
    return info if isinstance(info, dict) else {}


def _is_same(fd: int, path: Path) -> bool:
    """True if `path` itself (not a link's target) is the file open as `fd`."""
    try:
        a, b = os.fstat(fd), os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def _remove_if_same(fd: int, path: Path) -> None:
    """Remove the lock file `path` if it still is the file this process locked."""
    if _is_same(fd, path):
        path.unlink(missing_ok=True)


class RunLock:
    """Exclusive, re-entrant lock of a run folder (a context manager).

    Parameters
    ----------
    folder : path
        The run folder.
    create : bool
        Create the folder (and its parents) if missing; else a missing folder
        is a `FileNotFoundError`.
    field : str
        The option the folder came from, for error messages (``--out``).

    Attributes
    ----------
    stale : dict or None
        After `acquire`: what a stale lock file said about its dead holder.
    """

    def __init__(self, folder: str | os.PathLike[str], create: bool = True,
                 field: str = "run folder") -> None:
        self.folder = Path(folder)
        self.create = create
        self.field = field
        self.stale: dict | None = None
        self._key: Path | None = None

    @property
    def path(self) -> Path:
        return self.folder / LOCK_NAME

    def acquire(self) -> RunLock:
        """Claim the folder, or raise `InputError` naming the live holder."""
        if self.create:
            if self.folder.exists() and not self.folder.is_dir():
                raise InputError(f"{self.field} = {str(self.folder)!r}: is a file, not a "
                                 "folder; must be a run folder")
            self.folder.mkdir(parents=True, exist_ok=True)
        elif not self.folder.is_dir():
            raise FileNotFoundError(errno.ENOENT, "no such run folder", str(self.folder))
        key = Path(os.path.realpath(self.folder))
        with _guard:
            if key in _held:
                _held[key][1] += 1
                self._key = key
                return self
            fd = self._claim()
            _held[key] = [fd, 1]
            self._key = key
        return self

    def _refuse(self, what: str) -> InputError:
        return InputError(f"{self.field} = {str(self.folder)!r}: its lock file {self.path} "
                          f"is {what}; it must be a regular file of this tool's own (remove "
                          "it, or choose another folder)")

    def _open(self) -> int:
        """Open (or create) the lock file itself, never what a link points to."""
        flags = (os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
                 | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
        try:
            fd = os.open(self.path, flags, 0o644)
        except OSError as exc:
            if exc.errno in (errno.ELOOP, errno.EMLINK) or self.path.is_symlink():
                raise self._refuse("a symlink") from None
            if exc.errno in (errno.EISDIR, errno.ENXIO):
                try:
                    what = kind_of(os.lstat(self.path).st_mode)
                except OSError:
                    what = "not a regular file"
                raise self._refuse(what) from None
            raise
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_nlink > 1:
            os.close(fd)
            raise self._refuse(kind_of(st.st_mode) if not stat.S_ISREG(st.st_mode) else
                               f"a hard link to another file ({st.st_nlink} names)")
        return fd

    def _claim(self) -> int:
        for _ in range(20):
            fd = self._open()
            try:
                if fcntl is not None:
                    try:
                        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    except BlockingIOError:
                        info = _read_info(fd)
                        raise InputError(
                            f"{self.field} = {str(self.folder)!r}: in use by another run "
                            f"({_holder_text(info)}; lock file {self.path}); wait for it to "
                            "end or choose another folder") from None
                same = _is_same(fd, self.path)
                if not same:                    # its holder removed it meanwhile: retry
                    os.close(fd)
                    continue
                info = _read_info(fd)
                if info:
                    if fcntl is None and info.get("host") == socket.gethostname() and \
                            isinstance(info.get("pid"), int) and _pid_alive(info["pid"]):
                        raise InputError(   # pragma: no cover - without flock only
                            f"{self.field} = {str(self.folder)!r}: in use by another run "
                            f"({_holder_text(info)}; lock file {self.path})")
                    self.stale = dict(info)
                    if info.get("host") == socket.gethostname() and \
                            isinstance(info.get("pid"), int):
                        self.stale["alive"] = _pid_alive(info["pid"])
                mine = {"pid": os.getpid(), "host": socket.gethostname(),
                        "started": datetime.datetime.now().isoformat(timespec="seconds"),
                        "command": " ".join(sys.argv)[:500]}
                os.ftruncate(fd, 0)
                os.pwrite(fd, (json.dumps(mine) + "\n").encode(), 0)
                os.fsync(fd)
                return fd
            except BaseException:
                os.close(fd)
                raise
        raise InputError(f"{self.field} = {str(self.folder)!r}: could not claim lock file "
                         f"{self.path} (it keeps being replaced)")

    def stale_notice(self) -> str | None:
        """One line on a stale lock that was taken over, or None."""
        if not self.stale:
            return None
        state = "" if "alive" not in self.stale else (
            ", no longer running" if not self.stale["alive"] else
            ", a process of that pid runs now but does not hold the lock")
        return (f"{self.path}: took over a stale lock of {_holder_text(self.stale)}{state} "
                "(that run ended without releasing it)")

    def release(self) -> None:
        """Give the folder back (the file is removed when the outermost holder releases)."""
        key, self._key = self._key, None
        if key is None:
            return
        with _guard:
            entry = _held.get(key)
            if entry is None:
                return
            entry[1] -= 1
            if entry[1] > 0:
                return
            del _held[key]
            fd = entry[0]
            try:
                _remove_if_same(fd, key / LOCK_NAME)
            finally:
                os.close(fd)                    # closing releases the flock

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


@atexit.register
def _release_all() -> None:
    """At interpreter exit, remove the lock files this process still holds."""
    with _guard:
        for key, (fd, _) in list(_held.items()):
            del _held[key]
            try:
                _remove_if_same(fd, key / LOCK_NAME)
            except OSError:
                pass
            os.close(fd)


def is_locked_by_me(folder: str | os.PathLike[str]) -> bool:
    """True if this process holds the lock of `folder`."""
    return Path(os.path.realpath(folder)) in _held
