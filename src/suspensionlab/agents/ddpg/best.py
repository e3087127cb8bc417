"""A run folder's best policy and summary: one pair, never a policy beside another's summary.

``summary.json`` says how a run ended and which actor it kept; ``best_policy.safetensors``
is that actor. The summary records the policy file's sha256 (`SHA_KEY`), so that anyone
can tell that the two belong together, and its presence means "this run has ended"
(`evaluation.frontier` skips a run that has one). Three writes keep the pair true:

- `write_result`, at the end of a run, replaces the pair as a whole
  (`common.fileset.replace_files`, the summary last): after an error or a SIGKILL the
  folder holds the old pair or the new one (a kill in the middle leaves a journal that
  `recover` finishes on resume);
- `reopen`, when a resumed run goes on, removes the summary: the run has not ended, and
  the best policy may change;
- `write_best`, a better actor during the run, writes the policy file alone (atomically)
  after removing a summary that describes another actor.

So at every moment the folder holds a best policy with no summary (a run under way or
killed) or a best policy with the summary that describes it. Both files are the user's
outputs: a member that is a symlink is written through (into the folder it leads to;
links into two folders are refused by `check`, before any work).
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
from pathlib import Path

from ...common import fileset
from ...common.files import atomic_write_bytes, fsync_dir, real_target
from ...common.reading import MAX_JSON_BYTES, read_json
from ...common.validation import InputError

BEST_POLICY_FILE = "best_policy.safetensors"
SUMMARY_FILE = "summary.json"
PAIR = (BEST_POLICY_FILE, SUMMARY_FILE)
"""The pair, the summary (its index) last."""
TAG = "best_policy"
"""The `common.fileset` tag of the pair (its journal folders: ``.best_policy.*``)."""
SHA_KEY = "best_policy_sha256"
"""The summary's field with the sha256 of the best policy file's bytes."""


def sha256(data: bytes) -> str:
    """Hex sha256 of `data`."""
    return hashlib.sha256(data).hexdigest()


def check(run_dir: str | Path, field: str = "run folder") -> None:
    """`InputError` (naming `field`) unless the pair can be replaced as a whole in
    `run_dir`: both files, through their symlinks, in one folder, each a regular file or
    missing. Nothing is created."""
    fileset.set_folder(run_dir, PAIR, field)


def recover(run_dir: str | Path) -> str | None:
    """Finish a replacement of the pair that a kill interrupted (`common.fileset.recover`);
    one line on what was done, None if there was nothing to do."""
    return fileset.recover(run_dir, TAG, follow=PAIR)


def summary_sha(run_dir: str | Path) -> str | None:
    """The best policy sha256 the run folder's summary records; None without a summary,
    or for one that is damaged or records none."""
    path = Path(run_dir) / SUMMARY_FILE
    if not (path.exists() or path.is_symlink()):
        return None
    try:
        doc = read_json(path, "the run's summary (JSON)", MAX_JSON_BYTES)
    except (InputError, OSError):
        return None
    value = doc.get(SHA_KEY) if isinstance(doc, dict) else None
    return value if isinstance(value, str) else None


def _drop_summary(run_dir: Path) -> None:
    """Remove the summary (its target, for a symlink: the link stays, to be written
    through at the end of the run); only a regular file is removed."""
    target = real_target(run_dir / SUMMARY_FILE)
    try:
        if not stat.S_ISREG(os.lstat(target).st_mode):
            return
        os.unlink(target)
    except FileNotFoundError:
        return
    fsync_dir(target.parent)


def reopen(run_dir: str | Path) -> None:
    """A run that goes on has not ended: its summary is removed (`write_result` writes
    the next one)."""
    _drop_summary(Path(run_dir))


def write_best(run_dir: str | Path, data: bytes) -> Path:
    """Write the best policy file `data` during a run (atomically, through a symlink); a
    summary that describes another policy file is removed first."""
    run_dir = Path(run_dir)
    if (run_dir / SUMMARY_FILE).exists() and summary_sha(run_dir) != sha256(data):
        _drop_summary(run_dir)
    return atomic_write_bytes(run_dir / BEST_POLICY_FILE, data)


def write_result(run_dir: str | Path, data: bytes, summary: dict) -> dict:
    """Replace the pair at the end of a run: the best policy file `data` and `summary`
    (with `SHA_KEY` added) as a whole. Returns the summary written."""
    summary = {**summary, SHA_KEY: sha256(data)}
    fileset.replace_files(run_dir, TAG, {
        BEST_POLICY_FILE: data,
        SUMMARY_FILE: (json.dumps(summary, indent=2) + "\n").encode()})
    return summary
