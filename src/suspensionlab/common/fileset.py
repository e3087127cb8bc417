"""Files that belong together, replaced as a whole: the old set or the new one, never a mix.

An export bundle (``policy.onnx``, ``policy_b1.onnx`` and ``policy_manifest.json`` whose
sha256 entries describe them) is one output in several files. Each rename is atomic,
a set of renames is not, so the set is replaced by a small journal kept in the folder
itself (same file system, so every step is a rename):

1. *stage*: the new files are written into a fresh folder ``.<tag>.new-XXXX/`` beside
   the old ones (`Staging.path`), fsynced. A kill here leaves the old set untouched
   and a staging folder that the next run removes.
2. *keep*: the old set's files are hard-linked (copied where the file system has no
   hard links) into ``.<tag>.prev/``, so that an error later can put them back. An
   old file that cannot be linked (immutable, append-only) stops the replacement
   here, with nothing changed.
3. *commit*: the staging folder, with ``.plan.json`` (the names, in order, the
   last one the set's index: the manifest), is renamed to ``.<tag>.commit/``: one
   atomic rename. From here on the replacement is always finished, never undone by
   a kill.
4. *move*: the old index is removed first (a reader that checks the index's sha256
   never takes the half-moved set for a whole one), the new files are renamed over
   the old ones, old files the new set does not have are removed, and the new index
   comes last. An error here (not a kill) rolls back: ``.<tag>.commit/`` is renamed
   ``.<tag>.rollback/``, the kept old files go back, the new ones out: the old set,
   and the error is raised.
5. *clean*: the emptied journal folders are removed.

`recover` finishes what a killed process left: staging folders are removed (the old
set stands), a ``.commit/`` folder is moved in as in step 4 (the new set stands), a
``.rollback/`` one is rolled back (the old set stands). Each step is idempotent, so a
kill during a recovery is recovered from too. It runs before every replacement and
before a bundle is verified. Replacements of one
folder are serialised by an exclusive ``flock`` on the folder itself (no lock file is
created among the user's files).

By default the members are files of the tool's own, in the folder: a member name that
is a symlink, a folder or a special file is refused (`InputError`) before anything is
changed, since "replace the link" would destroy the user's link. A set that is the
user's output (a shipped policy and its JSON, a run folder's best policy and summary)
names its members up front (``follow``): a member that is a symlink is then written
through, as `files.atomic_write_bytes` writes through one, by replacing the set in the
folder its members lead to (`set_folder`; the journal lives there). Members that lead to
different folders cannot be replaced together (a rename is atomic within one folder
only) and are refused before any work. Old files to remove (`Staging.commit`'s
``remove``) are removed only while they are regular files.

`replace_files` is the short form for a set given as bytes.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

from .files import fsync_dir, kind_of, real_target
from .reading import MAX_JSON_BYTES, read_json
from .validation import InputError

try:
    import fcntl
except ImportError:                             # pragma: no cover - not POSIX
    fcntl = None

__all__ = ["Staging", "journal_names", "recover", "replace_files", "replace_set",
           "set_folder"]

PLAN = ".plan.json"
"""The journal's plan inside a commit folder: {"names": [...] (the new set, index last),
"remove": [...] (old files to remove), "kept": [...] (the old files kept in prev)}."""


def journal_names(tag: str) -> dict[str, str]:
    """The journal's folder names (and name prefixes) for set `tag` in its folder."""
    return {"new": f".{tag}.new-", "prev": f".{tag}.prev", "prev_tmp": f".{tag}.prev-",
            "commit": f".{tag}.commit", "rollback": f".{tag}.rollback", "old": f".{tag}.old-"}


@contextlib.contextmanager
def _folder_lock(folder: Path) -> Iterator[None]:
    """An exclusive flock on `folder` itself, held while its sets are replaced."""
    if fcntl is None:                           # pragma: no cover - not POSIX
        yield
        return
    fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0)
                 | getattr(os, "O_CLOEXEC", 0))
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _is_regular(path: Path) -> bool:
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except FileNotFoundError:
        return False


def _check_member(path: Path) -> None:
    """`InputError` unless `path` is missing or a regular file of its own (not a link)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    if stat.S_ISLNK(st.st_mode):
        what = "a symlink"
    elif not stat.S_ISREG(st.st_mode):
        what = kind_of(st.st_mode)
    else:
        return
    raise InputError(f"{path}: is {what}; the files of a set (a bundle, a policy and its "
                     "JSON) are replaced together, in their folder, so each must be a regular "
                     "file (remove it, or choose another folder)")


def set_folder(folder: str | os.PathLike[str], names: Sequence[str],
               field: str | None = None) -> tuple[Path, dict[str, str]]:
    """Where the set `names` of `folder` is replaced when its symlinks are written through.

    Each member is followed through its symlinks (every level; a dangling link names the
    file to create). Nothing is created.

    Returns
    -------
    (Path, dict)
        The folder every member leads to, and each member's name there (a member that is
        no symlink keeps its name).

    Raises
    ------
    InputError
        Members that lead to different folders, two members that lead to one file, or a
        member that is a folder, a pipe or a device (``field = 'folder': ...`` when
        `field` is given).
    """
    where = "" if field is None else f"{field} = {os.fspath(folder)!r}: "
    real = {name: real_target(Path(folder) / name) for name in names}
    parents = {p.parent for p in real.values()}
    if len(parents) > 1:
        shown = ", ".join(f"{n} → {p.parent}" for n, p in real.items())
        raise InputError(f"{where}the files {', '.join(names)} are replaced together, so "
                         f"they must lead to one folder, and their symlinks lead to several "
                         f"({shown}); link them into one folder, or remove the links")
    if len(set(real.values())) < len(real):
        shown = ", ".join(f"{n} → {p}" for n, p in real.items())
        raise InputError(f"{where}two of {', '.join(names)} are one file ({shown}); each "
                         "must be a file of its own")
    for name, path in real.items():
        try:
            st = os.stat(path)
        except (FileNotFoundError, NotADirectoryError):
            continue
        if not stat.S_ISREG(st.st_mode):
            shown = f"{name} (→ {path})" if (Path(folder) / name).is_symlink() else name
            raise InputError(f"{where}{shown} is {kind_of(st.st_mode)}; the files "
                             f"{', '.join(names)} are replaced together, so each must be a "
                             "regular file (remove it, or choose another folder)")
    target = parents.pop() if parents else real_target(folder)
    return target, {n: p.name for n, p in real.items()}


def _remove_tree(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif os.path.lexists(path):
        path.unlink()


def _read_plan(commit: Path) -> tuple[list[str], list[str], list[str]]:
    """(names, remove, kept) of a journal folder's plan."""
    plan = read_json(commit / PLAN, "the plan of an interrupted replacement", MAX_JSON_BYTES)
    parts = [plan.get(k) for k in ("names", "remove", "kept")] if isinstance(plan, dict) \
        else [None] * 3
    ok = (all(isinstance(p, list) for p in parts) and parts[0]
          and all(isinstance(n, str) and n and "/" not in n and n not in (".", "..")
                  for p in parts for n in p))
    if not ok:
        raise InputError(f"{commit / PLAN}: not the plan of a replacement (names, remove, "
                         f"kept); remove the folder {commit} by hand")
    return parts[0], parts[1], parts[2]


def _move_in(folder: Path, commit: Path, names: list[str], remove: list[str]) -> None:
    """Step 4: the index out, the files in, the left-over old files out, the index in.
    Idempotent (a second call after a kill continues where the first stopped)."""
    *files, index = names
    if (commit / index).exists() and os.path.lexists(folder / index):
        (folder / index).unlink()
    for name in files:
        if (commit / name).exists():
            os.replace(commit / name, folder / name)
    for name in remove:
        if name not in names and _is_regular(folder / name):
            (folder / name).unlink()
    fsync_dir(folder)
    if (commit / index).exists():
        os.replace(commit / index, folder / index)
    fsync_dir(folder)


def _roll_back(folder: Path, tag: str) -> None:
    """Undo step 4 after an error (or finish undoing it after a kill): the kept old files
    back, the new set's other files out. Idempotent."""
    j = journal_names(tag)
    commit, back, prev = folder / j["commit"], folder / j["rollback"], folder / j["prev"]
    if commit.is_dir():
        os.replace(commit, back)                # from here on, undone (never moved in again)
        fsync_dir(folder)
    names, remove, kept = _read_plan(back)
    for name in kept:
        if (prev / name).exists():
            os.replace(prev / name, folder / name)
    for name in names:
        if name not in kept and _is_regular(folder / name):
            (folder / name).unlink()
    fsync_dir(folder)


def _clean(folder: Path, tag: str) -> None:
    """Step 5 (and the garbage of a kill before step 3): the journal's folders."""
    j = journal_names(tag)
    for name in ("commit", "rollback"):         # renamed first: no longer a journal
        if (folder / j[name]).is_dir():
            os.replace(folder / j[name], tempfile.mkdtemp(prefix=j["old"], dir=folder))
    for entry in os.scandir(folder):
        if entry.name == j["prev"] or entry.name.startswith(
                (j["new"], j["prev_tmp"], j["old"])):
            _remove_tree(Path(entry.path))
    fsync_dir(folder)


def recover(folder: str | os.PathLike[str], tag: str,
            follow: Sequence[str] = ()) -> str | None:
    """Finish a replacement of set `tag` in `folder` that a killed process left.

    `follow` names the members of a set whose symlinks are written through (as given to
    `replace_set`): its journal is in the folder they lead to (`set_folder`).

    Returns
    -------
    str or None
        One line on what was done ("completed an interrupted replacement ...", "removed
        the staged files of an interrupted replacement ..."), None if there was nothing.
    """
    folder = set_folder(folder, follow)[0] if follow else Path(folder)
    if not folder.is_dir():
        return None
    j = journal_names(tag)
    entries = [e.name for e in os.scandir(folder)]
    if not any(n in (j["prev"], j["commit"], j["rollback"])
               or n.startswith((j["new"], j["prev_tmp"], j["old"])) for n in entries):
        return None
    with _folder_lock(folder):
        return _recover_locked(folder, tag)


def _recover_locked(folder: Path, tag: str) -> str | None:
    j = journal_names(tag)
    commit = folder / j["commit"]
    note = None
    if (folder / j["rollback"]).is_dir():
        _roll_back(folder, tag)
        note = (f"{folder}: rolled back an interrupted replacement of {tag!r} (the previous "
                "files stand)")
    elif commit.is_dir():
        names, remove, _ = _read_plan(commit)
        _move_in(folder, commit, names, remove)
        note = (f"{folder}: completed an interrupted replacement of {', '.join(names)} "
                "(the new files were complete)")
    elif any(n.startswith(j["new"]) for n in os.listdir(folder)):
        note = (f"{folder}: removed the staged files of an interrupted replacement of "
                f"{tag!r} (the previous files stand)")
    _clean(folder, tag)
    return note


class Staging:
    """A fresh folder to write a new set into, then `commit` it over the old one.

    Use `replace_set` to get one; write the new files into `path`.
    """

    def __init__(self, folder: Path, tag: str, names: Mapping[str, str] | None = None,
                 given: Path | None = None) -> None:
        self.folder = folder
        """The folder the set is replaced in (where followed symlinks lead)."""
        self.tag = tag
        self.names = dict(names or {})
        """Member name → its name in `folder` (they differ for a symlink followed)."""
        self.given = folder if given is None else given
        """The folder the caller named."""
        self.path = Path(tempfile.mkdtemp(prefix=journal_names(tag)["new"], dir=folder))
        """Where the new files go (same file system as `folder`)."""
        self.recovered: str | None = None
        """What `recover` did before this replacement, if anything."""

    def file(self, name: str) -> Path:
        """Where to write member `name` in the staging folder."""
        return self.path / self.names.get(name, name)

    def commit(self, names: Sequence[str], remove: Sequence[str] = ()) -> list[Path]:
        """Replace the set: `names` (files in `path`; the last one the set's index) go
        into the folder, files named in `remove` (the old set's) that `names` lacks are
        removed. The old set or the new one is left, whatever happens.

        Returns
        -------
        list of Path
            The new files as the caller named them (in the folder it gave), in the order
            of `names`.

        Raises
        ------
        InputError
            A member in the folder that is not a regular file, or an old file that
            cannot be replaced (immutable, append-only): nothing was changed.
        OSError
            An error while moving the files in: the old set was put back.
        """
        given = list(names)
        names = [self.names.get(n, n) for n in given]
        remove = [self.names.get(r, r) for r in remove if self.names.get(r, r) not in names]
        folder, j = self.folder, journal_names(self.tag)
        for name in names:
            if name == PLAN or not _is_regular(self.path / name):
                raise InputError(f"{self.path / name}: was not written; cannot commit")
            _check_member(folder / name)
        for name in names:
            _fsync_file(self.path / name)
        kept = [n for n in [*names, *remove] if _is_regular(folder / n)]
        plan = {"names": names, "remove": remove, "kept": kept}
        (self.path / PLAN).write_text(json.dumps(plan) + "\n", encoding="utf-8")
        _fsync_file(self.path / PLAN)
        fsync_dir(self.path)
        self._keep_old(kept)
        os.replace(self.path, folder / j["commit"])                 # the commit point
        fsync_dir(folder)
        try:
            _move_in(folder, folder / j["commit"], names, remove)
        except BaseException:
            _roll_back(folder, self.tag)        # the old set, then the error
            _clean(folder, self.tag)
            raise
        _clean(folder, self.tag)
        return [self.given / n for n in given]

    def _keep_old(self, present: list[str]) -> None:
        """Step 2: the old files, linked into ``.<tag>.prev`` (refused: nothing changed)."""
        j = journal_names(self.tag)
        tmp = Path(tempfile.mkdtemp(prefix=j["prev_tmp"], dir=self.folder))
        try:
            for name in present:
                try:
                    os.link(self.folder / name, tmp / name)
                except OSError as exc:
                    if exc.errno == errno.EPERM and _is_protected(self.folder / name):
                        raise InputError(
                            f"{self.folder / name}: cannot be replaced (the file is immutable "
                            "or append-only: chattr -i / -a); the folder was left as it "
                            "was") from None
                    if exc.errno not in (errno.EPERM, errno.EXDEV, errno.ENOTSUP,
                                         errno.EMLINK, errno.EOPNOTSUPP):
                        raise
                    shutil.copyfile(self.folder / name, tmp / name)   # no hard links here
                    _fsync_file(tmp / name)
            fsync_dir(tmp)
            os.replace(tmp, self.folder / j["prev"])
        except BaseException:
            _remove_tree(tmp)
            self.abort()
            raise

    def abort(self) -> None:
        """Drop the staged files (the old set stays)."""
        _remove_tree(self.path)


def _is_protected(path: Path) -> bool:
    """True if `path` carries the immutable or append-only attribute (Linux), or cannot be
    told: a hard link refused with EPERM on a file system that has them."""
    try:
        import array
        import fcntl as _f

        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        try:
            buf = array.array("l", [0])
            _f.ioctl(fd, 0x80086601, buf)       # FS_IOC_GETFLAGS
            return bool(buf[0] & (0x10 | 0x20))  # FS_IMMUTABLE_FL | FS_APPEND_FL
        finally:
            os.close(fd)
    except (OSError, ImportError, AttributeError):
        return False


@contextlib.contextmanager
def replace_set(folder: str | os.PathLike[str], tag: str,
                follow: Sequence[str] = ()) -> Iterator[Staging]:
    """A `Staging` for set `tag` in `folder` (created if missing), under the folder's lock.

    The caller writes the new files into ``staging.path`` (``staging.file(name)``) and
    calls ``staging.commit(names, remove)``; leaving the block without a commit (an
    exception) drops the staged files and leaves the old set. An interrupted earlier
    replacement is finished first (``staging.recovered`` says so).

    `follow` names the members whose symlinks are written through (module docstring):
    the set is then replaced in the folder they lead to, `InputError` if that is not one
    folder (`set_folder`).
    """
    given = Path(folder)
    if follow:
        folder, names = set_folder(given, follow)
    else:
        folder, names = given, {}
    folder.mkdir(parents=True, exist_ok=True)
    with _folder_lock(folder):
        recovered = _recover_locked(folder, tag)
        staging = Staging(folder, tag, names, given)
        staging.recovered = recovered
        try:
            yield staging
        finally:
            staging.abort()                     # a no-op after a commit (the folder moved)


def replace_files(folder: str | os.PathLike[str], tag: str,
                  files: Mapping[str, bytes]) -> list[Path]:
    """Replace the set `files` (name → content, the last one the set's index) in `folder`
    as a whole, writing through members that are symlinks (`replace_set` with `follow`).

    Returns
    -------
    list of Path
        The files as named in `folder`, in the order of `files`.
    """
    names = list(files)
    with replace_set(folder, tag, follow=names) as staging:
        for name, data in files.items():
            staging.file(name).write_bytes(data)
        return staging.commit(names)
