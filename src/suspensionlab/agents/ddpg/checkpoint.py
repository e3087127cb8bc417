"""Checkpoints: torch state_dicts in one file, checksummed, written atomically.

A checkpoint is a plain dict of tensors, numbers, strings, lists and dicts
(network and optimizer state_dicts, the replay buffer, generator states),
saved with `torch.save` and read back with ``torch.load(weights_only=True)``:
no pickled objects, so loading never runs code. The dict carries a SHA-256
over all its content (``"sha256"``), checked on load, so a truncated file (the
zip reader fails) and a damaged one (the digest differs) are both rejected
with an `InputError` that says so. Writes go to a temp file in the same
folder, are fsynced, then renamed over the old file, and the folder is
fsynced: a kill or a power cut at any moment leaves either the old or the new
checkpoint, never a partial one.

The checkpoint it replaces is kept beside it as ``<stem>.prev<suffix>``
(``checkpoint.prev.pt``; a hard link made before the rename, so the
checkpoint's own name never goes missing): one damaged file (a flipped byte, a
truncation by a full disk) leaves the run resumable. `load_newest_checkpoint`
reads the newest valid one and reports the files it rejected.

A valid digest proves the bytes are the ones written, not that their writer put the
right things in them, so the trainers read each field through `field` (its type,
its range, a state_dict that fits the network) and `load_newest_checkpoint` treats a
field that does not fit like a damaged file: one line naming the file and the field,
and the previous checkpoint is used. A checkpoint path that is a named pipe, a
device or a folder is refused the same way (`common.reading`: nothing blocks, nothing
is read without a size limit).

Each trainer writes its own format name (``"suspensionlab-<trainer>-checkpoint"``,
`agents.run_folder`: DDPG's `FORMAT`, the APG trainers' their own), so that a run folder
says whose it is; a reader names the formats it takes (any trainer's by default).
"""

from __future__ import annotations

import errno
import hashlib
import io
import json
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import torch

from ...common.files import atomic_write_bytes, real_target
from ...common.limits import memory_limit
from ...common.reading import open_regular_file
from ...common.validation import InputError

T = TypeVar("T")
LINK_SUFFIX = ".link.tmp"
"""Suffix of the temp hard link that becomes the kept previous checkpoint."""

FORMAT = "suspensionlab-ddpg-checkpoint"
"""Value of the ``"format"`` key of the DDPG trainer's checkpoints (the default)."""
FORMAT_PATTERN = re.compile(r"suspensionlab-[a-z0-9-]+-checkpoint")
"""Every trainer's format name (`agents.run_folder`)."""
VERSION = 1
"""Layout version; a checkpoint of another version is rejected."""


def _feed(h, obj, path: str) -> None:
    """Hash `obj` (nested dicts/lists of tensors and plain values) deterministically."""
    if isinstance(obj, torch.Tensor):
        t = obj.detach().cpu().contiguous()
        h.update(f"{path}|T|{t.dtype}|{tuple(t.shape)}|".encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b"")
    elif isinstance(obj, dict):
        h.update(f"{path}|D|{len(obj)}|".encode())
        for key in sorted(obj, key=lambda k: (type(k).__name__, str(k))):
            _feed(h, obj[key], f"{path}/{type(key).__name__}:{key}")
    elif isinstance(obj, (list, tuple)):
        h.update(f"{path}|L|{len(obj)}|".encode())
        for i, item in enumerate(obj):
            _feed(h, item, f"{path}/{i}")
    else:
        h.update(f"{path}|V|{type(obj).__name__}|{obj!r}|".encode())


def digest(state: dict) -> str:
    """SHA-256 of a checkpoint dict, ignoring its own ``"sha256"`` entry."""
    h = hashlib.sha256()
    _feed(h, {k: v for k, v in state.items() if k != "sha256"}, "")
    return h.hexdigest()


def previous_path(path: str | Path) -> Path:
    """Where the checkpoint `path` replaced is kept: ``checkpoint.pt`` → ``checkpoint.prev.pt``."""
    path = Path(path)
    return path.with_name(f"{path.stem}.prev{path.suffix}")


def save_checkpoint(path: str | Path, state: dict, keep_previous: bool = True,
                    format_name: str = FORMAT) -> Path:
    """Write `state` (plus the trainer's `format_name`, version and digest) atomically to
    `path`.

    With `keep_previous`, the file it replaces stays readable as `previous_path`.
    """
    if not FORMAT_PATTERN.fullmatch(format_name):
        raise ValueError(f"format_name = {format_name!r}: not a trainer's checkpoint format")
    full = {**state, "format": format_name, "version": VERSION}
    full["sha256"] = digest(full)
    buf = io.BytesIO()
    torch.save(full, buf)
    target = real_target(path)
    if keep_previous and target.is_file():
        _keep(target, previous_path(target))
    return atomic_write_bytes(path, buf.getvalue())


def link_temp_name(path: str | Path) -> str:
    """Name of the temp hard link `save_checkpoint` makes beside `previous_path(path)`."""
    return previous_path(path).name + LINK_SUFFIX


def _keep(current: Path, previous: Path) -> None:
    """Make `previous` hold what `current` holds now, without `current` ever going missing."""
    link = previous.with_name(previous.name + LINK_SUFFIX)
    link.unlink(missing_ok=True)
    try:
        os.link(current, link)                  # same inode: no copy, no window
    except OSError as exc:
        if exc.errno not in (errno.EPERM, errno.EXDEV, errno.ENOTSUP, errno.EMLINK):
            raise
        link.write_bytes(current.read_bytes())  # a file system without hard links
    os.replace(link, previous)


def load_newest_checkpoint(path: str | Path, set_aside: bool = True,
                           use: Callable[[dict], Any] | None = None,
                           formats: tuple[str, ...] | None = None
                           ) -> tuple[Any, Path, list[str]] | None:
    """The newest valid checkpoint of `path` and its kept previous one.

    With `set_aside`, a rejected newer file is renamed ``<name>.rejected`` (or
    ``.rejected.1``, ... if that is taken) when an older one is used, so that the next
    save does not keep it as the fallback in place of the valid one.

    Parameters
    ----------
    path : str or Path
        The checkpoint (``run/checkpoint.pt``).
    set_aside : bool
        Rename a rejected newer file out of the way (see above).
    use : callable, optional
        Applied to each verified state, newest first (a trainer restoring itself from
        it). An `InputError` from it rejects that file as a damaged one is, with the
        file's name in front of its message, and the next file is tried; what it
        returns is returned in place of the state.
    formats : tuple of str, optional
        The format names taken (`load_checkpoint`); any trainer's if None.

    Returns
    -------
    (state, used, rejected) or None
        The verified state (or what `use` made of it), the file it came from, and one
        message per newer file that was rejected (empty when `path` itself was valid);
        None when neither file exists.

    Raises
    ------
    InputError
        When every existing file is damaged (the message names each and why).
    """
    path = Path(path)
    rejected: list[str] = []
    found = False
    for candidate in (path, previous_path(path)):
        if not candidate.exists():
            continue
        found = True
        try:
            state = load_checkpoint(candidate, formats)
            if use is not None:
                try:
                    state = use(state)
                except InputError as exc:
                    raise InputError(f"{candidate}: {exc}") from exc
        except InputError as exc:
            rejected.append(str(exc))
            continue
        if rejected and set_aside and candidate != path and path.exists():
            os.replace(path, _free_name(path.with_name(path.name + ".rejected")))
        return state, candidate, rejected
    if not found:
        return None
    raise InputError("no valid checkpoint: " + "; ".join(rejected))


def _free_name(path: Path) -> Path:
    """`path`, or ``<path>.1``, ``.2``, ... : the first name not taken (nothing is replaced)."""
    n, free = 0, path
    while free.exists() or free.is_symlink():
        n += 1
        free = path.with_name(f"{path.name}.{n}")
    return free


def field(state: dict, name: str, convert: Callable[[Any], T], allowed: str) -> T:
    """``convert(state[name])``, or an `InputError` naming the field and what it must be.

    Parameters
    ----------
    state : dict
        A verified checkpoint.
    name : str
        The field; dots go into nested dicts (``"best.score"``).
    convert : callable
        Checks and converts the value (`count`, `number`, `json_of`, a module's
        ``load_state_dict``); any exception it raises rejects the field.
    allowed : str
        What the field must be, for the message.
    """
    value: Any = state
    for part in name.split("."):
        if not isinstance(value, dict) or part not in value:
            raise InputError(f"checkpoint field {name!r} is missing; must be {allowed}")
        value = value[part]
    try:
        return convert(value)
    except InputError as exc:
        raise InputError(f"checkpoint field {name!r} = {_short(value)}: must be {allowed} "
                         f"({exc})") from exc
    except (KeyError, IndexError, TypeError, ValueError, RuntimeError, AttributeError) as exc:
        first = " ".join(str(exc).split())[:200]
        raise InputError(f"checkpoint field {name!r} = {_short(value)}: must be {allowed} "
                         f"({type(exc).__name__}: {first})") from exc


def _short(value: Any) -> str:
    if isinstance(value, (dict, list, tuple, torch.Tensor)):
        return f"<{type(value).__name__}>"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def count(value: Any) -> int:
    """An integer >= 0 (not a bool, not a float): step and episode counters."""
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= 0):
        raise ValueError("not an integer >= 0")
    return value


def number(value: Any) -> float:
    """A real number (int or float, not a bool); ±inf (an unset best score) and nan (a
    metric of a run that failed) are numbers too."""
    if not (isinstance(value, (int, float)) and not isinstance(value, bool)):
        raise ValueError("not a number")
    return float(value)


def json_of(kind: type) -> Callable[[Any], Any]:
    """A converter of a JSON string whose document is a `kind` (list or dict)."""
    def convert(value: Any) -> Any:
        if not isinstance(value, str):
            raise TypeError(f"a {type(value).__name__}, not a JSON string")
        doc = json.loads(value)
        if not isinstance(doc, kind):
            raise TypeError(f"JSON of a {type(doc).__name__}, not of a {kind.__name__}")
        return doc
    return convert


def tensors(value: Any) -> dict | None:
    """None, or a dict of name → tensor (an actor's state_dict kept in the checkpoint)."""
    if value is None:
        return None
    if not (isinstance(value, dict) and all(isinstance(k, str) and isinstance(v, torch.Tensor)
                                            for k, v in value.items())):
        raise TypeError("not a dict of tensors")
    return value


def load_checkpoint(path: str | Path, formats: tuple[str, ...] | None = None) -> dict:
    """Read and verify a checkpoint; `InputError` if it is truncated, damaged or foreign
    (its format name none of `formats`; any trainer's, `FORMAT_PATTERN`, if None)."""
    path = Path(path)
    try:
        fh = open_regular_file(path, "a suspensionlab checkpoint", memory_limit())
    except FileNotFoundError:
        raise FileNotFoundError(errno.ENOENT, "checkpoint not found", str(path)) from None
    try:
        with fh:
            state = torch.load(fh, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises OSError, RuntimeError, UnpicklingError, ...
        first = str(exc).splitlines()[0] if str(exc) else ""
        raise InputError(f"{path}: not a readable checkpoint, the file is truncated or corrupt "
                         f"({type(exc).__name__}: {first})") from exc
    found = state.get("format") if isinstance(state, dict) else type(state).__name__
    ok = (isinstance(found, str) and FORMAT_PATTERN.fullmatch(found) is not None
          if formats is None else found in formats)
    if not isinstance(state, dict) or not ok:
        allowed = ("a suspensionlab trainer's, 'suspensionlab-<trainer>-checkpoint'"
                   if formats is None else " or ".join(map(repr, formats)))
        raise InputError(f"{path}: format = {found!r}: must be {allowed}")
    if state.get("version") != VERSION:
        raise InputError(f"{path}: checkpoint version = {state.get('version')!r}: this "
                         f"suspensionlab reads version {VERSION}")
    if state.get("sha256") != digest(state):
        raise InputError(f"{path}: checksum mismatch, the checkpoint is corrupt")
    return state
