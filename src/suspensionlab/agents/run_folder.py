"""A trainer's run folder, once for every trainer: whose it is, its config, its checkpoints
in the trainer's own format, the lock and the resume, the thread cap.

A run folder holds its trainer's config file (`RunKind.config_file`, which tells the kind:
`kind_of`), ``checkpoint.pt`` and ``checkpoint.prev.pt`` (`ddpg.checkpoint`: checksummed,
written atomically, the previous one kept; their ``"format"`` the trainer's
`RunKind.format`) and ``.lock`` while a process writes it (`common.lock.RunLock`), besides
the trainer's own outputs (a log, a policy file).

- `refuse_taken`: a new run is refused a folder that holds any trainer's run;
- `read_config`: the saved config of a run to resume;
- `resume`: under the lock, the temp files of killed writes removed, the newest valid
  checkpoint of the trainer's formats restored into a fresh trainer (a damaged newer file
  set aside and the previous one used, with a notice that says why);
- `save_checkpoint`: a checkpoint in the trainer's format;
- `use_threads`, `threads_notice`: a resumed run whose config came from a larger machine
  runs on the cores there are and says so in one WARNING line.

The DDPG trainer, the quarter-car APG trainer and the car APG trainer use these; a run
folder an earlier version wrote stays resumable (`RunKind.reads`: the APG trainer's
checkpoints once carried DDPG's format name).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..common.files import atomic_write_bytes, remove_stale_temps
from ..common.limits import thread_count, threads_warning
from ..common.lock import RunLock
from ..common.reading import read_json
from ..common.validation import InputError
from .ddpg import checkpoint as ckpt

CHECKPOINT_FILE = "checkpoint.pt"
"""Every trainer's checkpoint (the previous one beside it: `ddpg.checkpoint.previous_path`)."""


@dataclass(frozen=True)
class RunKind:
    """What tells one trainer's run folder from another's, and how it is counted."""

    trainer: str
    """The trainer's module (the checkpoints' and policy files' ``trainer`` key)."""
    config_file: str
    """Its config file's name in the run folder."""
    format: str
    """The ``"format"`` name of its checkpoints."""
    unit: str
    """Its budget's unit: the trainer's counter attribute ("episode", "iteration"); the
    config's budget field is this plus "s"."""
    label: str
    """What its run folder is called in messages ("an APG run folder")."""
    reads: tuple[str, ...] = ()
    """Further checkpoint formats it resumes from (run folders of earlier versions)."""

    @property
    def formats(self) -> tuple[str, ...]:
        """Every checkpoint format it reads, its own first."""
        return (self.format, *self.reads)


DDPG = RunKind("suspensionlab.agents.ddpg", "config.json", ckpt.FORMAT, "episode",
               "a run folder")
APG = RunKind("suspensionlab.agents.apg", "apg.json", "suspensionlab-apg-checkpoint",
              "iteration", "an APG run folder", reads=(ckpt.FORMAT,))
CAR_APG = RunKind("suspensionlab.agents.apg.cars", "apg_car.json",
                  "suspensionlab-apg-car-checkpoint", "iteration", "a car APG run folder")
KINDS = (DDPG, APG, CAR_APG)
"""Every trainer's run folder."""


def _present(path: Path) -> bool:
    return path.exists() or path.is_symlink()


def kind_of(run_dir: str | Path) -> RunKind | None:
    """The kind of run folder `run_dir` is, by its config file; None if it holds none."""
    run_dir = Path(run_dir)
    for kind in KINDS:
        if _present(run_dir / kind.config_file):
            return kind
    return None


def refuse_taken(run_dir: str | Path, field: str = "--out") -> None:
    """`InputError` naming `field` if `run_dir` holds any trainer's run (its config or a
    checkpoint): a new run never writes over one."""
    run_dir = Path(run_dir)
    names = [*(k.config_file for k in KINDS), CHECKPOINT_FILE,
             ckpt.previous_path(CHECKPOINT_FILE).name]
    held = [n for n in names if _present(run_dir / n)]
    if held:
        raise InputError(f"{field} = {str(run_dir)!r}: holds a run already ({held[0]}); "
                         f"resume it with --resume {run_dir} or choose another folder")


def read_config(run_dir: str | Path, kind: RunKind, from_dict: Callable[..., Any]) -> Any:
    """The saved config of a `kind` run folder (``from_dict(doc, source=path)``);
    `FileNotFoundError` if it is not one."""
    path = Path(run_dir) / kind.config_file
    if not _present(path):
        raise FileNotFoundError(f"--resume {run_dir}: no {kind.config_file} there (not "
                                f"{kind.label})")
    what = "run" if kind is DDPG else kind.label.split(" ", 1)[1].removesuffix(" folder")
    return from_dict(read_json(path, f"the {what}'s config (JSON)"), source=str(path))


def write_config(run_dir: str | Path, kind: RunKind, text: str) -> Path:
    """Write the run's config file atomically."""
    return atomic_write_bytes(Path(run_dir) / kind.config_file, text.encode())


def save_checkpoint(run_dir: str | Path, kind: RunKind, state: dict) -> Path:
    """`state` as the run folder's checkpoint, in the trainer's format (the previous one
    kept)."""
    return ckpt.save_checkpoint(Path(run_dir) / CHECKPOINT_FILE, state, format_name=kind.format)


def load_newest(run_dir: str | Path, kind: RunKind, set_aside: bool = False):
    """`ddpg.checkpoint.load_newest_checkpoint` of the run folder in the trainer's formats."""
    return ckpt.load_newest_checkpoint(Path(run_dir) / CHECKPOINT_FILE, set_aside=set_aside,
                                       formats=kind.formats)


def resume(run_dir: str | Path, kind: RunKind, files: Iterable[str],
           restored: Callable[[dict], Any], recover: Callable[[Path], Any] | None = None,
           sync: Callable[[Any], Any] | None = None) -> tuple[Any | None, str | None]:
    """The trainer restored from the newest valid checkpoint of `run_dir`, under its lock.

    Parameters
    ----------
    run_dir : path
        An existing run folder of `kind`.
    files : iterable of str
        The names the trainer writes there: temp files of killed writes of them go.
    restored : callable
        A verified checkpoint state → a fresh trainer loaded from it (an `InputError`
        rejects that file, and the previous one is tried).
    recover : callable, optional
        Called with the folder first (finishing a replacement a kill interrupted).
    sync : callable, optional
        Called with the restored trainer before the lock is released.

    Returns
    -------
    (trainer, notice)
        None for the trainer when the folder has no checkpoint yet; the notice says which
        newer files were rejected and which checkpoint was used (None when the newest was).
    """
    run_dir = Path(run_dir)
    with RunLock(run_dir, create=False, field="--resume"):  # no other writer meanwhile
        remove_stale_temps(run_dir, files, exact=[ckpt.link_temp_name(CHECKPOINT_FILE)])
        if recover is not None:
            recover(run_dir)
        found = ckpt.load_newest_checkpoint(run_dir / CHECKPOINT_FILE, use=restored,
                                            formats=kind.formats)
        if found is not None and sync is not None:
            sync(found[0])
    if found is None:
        return None, None
    trainer, used, rejected = found
    notice = None
    if rejected:
        notice = (f"{'; '.join(rejected)}; resuming from the previous checkpoint {used} "
                  f"({kind.unit} {getattr(trainer, kind.unit)})")
    return trainer, notice


def use_threads(threads: int) -> int:
    """Set torch's intra-op threads to `threads`, at most this machine's cores; the count
    used."""
    import torch

    used = thread_count(threads)
    torch.set_num_threads(used)
    return used


def threads_notice(threads: int, run_dir: str | Path, kind: RunKind) -> str | None:
    """The one WARNING line of a resumed run whose saved `threads` exceed this machine's
    cores (`common.limits.threads_warning`), None when they fit."""
    return threads_warning(threads, f"{Path(run_dir) / kind.config_file}: torch_threads")
