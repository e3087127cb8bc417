"""Run a sweep on Ray Tune: locally (Ray in-process, one trial per core) or on a cluster.

A sweep folder holds::

    sweep.json        the checked sweep file, as JSON (what --resume reads)
    .lock             while a driver runs the sweep (`common.lock.RunLock`)
    trials/<key>/     each trial's run folder and result.json (`trial`)
    tune/             Ray Tune's experiment state (its restore point)
    results.json      every trial and the per-configuration summary (`results`)
    results.txt       the table; results.png the figure

Resume (`run_sweep(..., resume=True)`) restores Tune's experiment when it can
(`Tuner.restore`, unfinished and errored trials resumed), else starts Tune again over
the same trials; either way a trial with a result.json returns it at once and an
interrupted one resumes from its own checkpoint, so no finished trial is trained again.
`load_saved_spec` reads ``sweep.json`` back for a resume (`common.reading`, then the
checks of `SweepSpec.from_json`): a damaged file is one line naming it.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

from ..common import interrupts
from ..common.files import atomic_write_bytes
from ..common.limits import machine_cores, require_threads
from ..common.reading import MAX_JSON_BYTES, read_text
from ..common.validation import InputError
from .progress import TrialLog, Watcher, start_line
from .results import summarize, table, to_json
from .spec import SweepSpec, trials
from .trial import stored_result, tune_trainable

SPEC_FILE = "sweep.json"
TRIALS_DIR = "trials"
TUNE_DIR = "tune"
NO_TUNE_SIGINT = "TUNE_DISABLE_SIGINT_HANDLER"
"""Ray Tune's switch for its own SIGINT handler, set while the sweep runs: Ctrl-C then stops
a sweep as it stops every command (`common.interrupts`)."""
INSTALL_HINT = "pip install 'suspensionlab[sweep]'  (or: pip install 'ray[tune]')"


def import_ray():
    """Ray and Ray Tune, or an `InputError` that says how to install them."""
    try:
        import ray
        from ray import tune
    except ImportError:
        raise InputError(f"ray = not installed: must be installed for sweep ({INSTALL_HINT})"
                         ) from None
    return ray, tune


def _init_ray(ray, address: str | None, cpus: int | None = None) -> None:
    """Join the cluster at `address` (or RAY_ADDRESS), else start Ray in this process with
    `cpus` CPUs (default one per core)."""
    if ray.is_initialized():
        return
    address = address or os.environ.get("RAY_ADDRESS") or None
    common = {"include_dashboard": False, "log_to_driver": False, "configure_logging": False}
    if address:
        ray.init(address=address, **common)
    else:
        ray.init(num_cpus=cpus or machine_cores(), **common)


def check_cpus(spec: SweepSpec, address: str | None = None, cpus: int | None = None,
               cluster_cpus: float | None = None) -> None:
    """`InputError` unless a trial's ``cpus_per_trial`` fits the Ray it runs on: a local
    Ray's `cpus` (at most this machine's cores, the default), or a cluster's CPUs
    (`cluster_cpus`, once joined). Ray would wait forever for a trial that cannot fit."""
    cores = machine_cores()
    if cpus is not None:
        require_threads(cpus, "--cpus")
    local = not (address or os.environ.get("RAY_ADDRESS"))
    have = (cpus or cores) if local else cluster_cpus
    if have is not None and spec.cpus_per_trial > have:
        where = (f"the {have} CPUs of the local Ray" + ("" if cpus else " (this machine's cores)")
                 if local else f"the {have:g} CPUs of the Ray cluster")
        raise InputError(f"{spec.source}: resources.cpus_per_trial = {spec.cpus_per_trial}: "
                         f"must be at most {where}; no trial could start")


def run_sweep(spec: SweepSpec, out: str | Path, address: str | None = None,
              resume: bool = False, verbose: int = 0, cpus: int | None = None,
              progress: bool = True) -> dict[str, Any]:
    """Run (or resume) every trial of `spec` into folder `out`; write the results.

    `cpus`: CPUs of a local Ray (default: one per core; trials run `cpus // cpus_per_trial`
    at a time); ignored when joining a cluster. `progress`: a line on stderr as the sweep
    starts and per finished trial, with the best so far (`progress`).

    Ctrl-C and SIGTERM (`common.interrupts`) stop the sweep as they stop every command: a
    `KeyboardInterrupt` out of Tune (its own SIGINT handler, which would end the run
    quietly and name ``Tuner.restore``, is off), the local Ray shut down, no results
    written; the trials' folders keep what they finished, for ``--resume``.

    Returns the summary (`results.summarize`) with ``"results"`` (each trial's result).
    """
    ray, tune = import_ray()
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out / SPEC_FILE, spec.to_json().encode())
    root = out / TRIALS_DIR
    root.mkdir(exist_ok=True)
    todo = trials(spec)
    stored = {t["key"]: stored_result(root / t["key"]) for t in todo}
    pending = [t for t in todo if stored[t["key"]] is None]
    log = TrialLog(spec, len(todo))
    if progress:
        local = not (address or os.environ.get("RAY_ADDRESS"))
        at_once = (cpus or machine_cores()) // spec.cpus_per_trial if local else None
        log.write(start_line(spec, len(todo), len(todo) - len(pending),
                             None if not pending else at_once,
                             "the local Ray" if local else "the Ray cluster"))
        for t in todo:
            if stored[t["key"]] is not None:
                log.write(log.line(stored[t["key"]], before=True))
    if pending:
        check_cpus(spec, address, cpus)
        started = not ray.is_initialized()
        _init_ray(ray, address, cpus)
        interrupts.reclaim_sigterm()        # ray.init makes SIGTERM a sys.exit
        try:
            _fit(spec, out, ray, tune, todo, root, address, cpus, resume, verbose,
                 log if progress else None)
        except KeyboardInterrupt:
            if started:
                ray.shutdown()              # the trials stop now, not at the process's exit
            raise
    results = [stored_result(root / t["key"]) for t in todo]
    results = [r for r in results if r is not None]
    summary = summarize(spec, results)
    atomic_write_bytes(out / "results.json", to_json(summary, results))
    atomic_write_bytes(out / "results.txt", (table(summary) + "\n").encode())
    from .plots import sweep_figure

    atomic_write_bytes(out / "results.png", sweep_figure(summary))
    return {**summary, "results": results}


def _fit(spec: SweepSpec, out: Path, ray, tune, todo: list, root: Path,
         address: str | None, cpus: int | None, resume: bool, verbose: int,
         log: TrialLog | None) -> None:
    """Tune's run over the trials (restored when it can be); failed trials named on stderr."""
    check_cpus(spec, address, cpus, ray.cluster_resources().get("CPU", 0.0))
    watcher = None if log is None else Watcher(log, [root / t["key"] for t in todo])
    before = os.environ.get(NO_TUNE_SIGINT)
    os.environ[NO_TUNE_SIGINT] = "1"
    try:
        trainable = tune.with_resources(tune_trainable, {"cpu": spec.cpus_per_trial})
        space = {"spec": spec.to_json(), "root": str(root),
                 "trial": tune.grid_search(todo)}
        path = out / TUNE_DIR / spec_name(spec)
        if resume and tune.Tuner.can_restore(str(path)):
            tuner = tune.Tuner.restore(str(path), trainable, resume_unfinished=True,
                                       resume_errored=True, param_space=space)
        else:
            tuner = tune.Tuner(
                trainable, param_space=space,
                run_config=tune.RunConfig(name=spec_name(spec), storage_path=str(out / TUNE_DIR),
                                          verbose=verbose,
                                          failure_config=tune.FailureConfig(max_failures=1)))
        if watcher is not None:
            watcher.start()
        grid = tuner.fit()
    finally:
        if watcher is not None:
            watcher.stop()
        if before is None:
            os.environ.pop(NO_TUNE_SIGINT, None)
        else:
            os.environ[NO_TUNE_SIGINT] = before
    errors = [str(r.error).splitlines()[0] for r in grid if r.error is not None]
    if log is not None:
        for r in grid:
            key = (r.config or {}).get("trial", {}).get("key", "?")
            if r.error is not None and key not in log.seen:
                log.write(log.failed(key, str(r.error).strip().splitlines()[-1]))
    if errors:
        print(f"sweep: {len(errors)} trial(s) failed: {errors[0]}", file=sys.stderr)


def load_saved_spec(folder: str | Path) -> SweepSpec:
    """The spec a sweep folder keeps (``sweep.json``), read and checked for a resume.

    Raises
    ------
    FileNotFoundError
        If the folder has no ``sweep.json``.
    InputError
        For one that is not a regular file, too large, not JSON, not an object, or has
        a missing, unknown or bad field (one line naming the file).
    """
    path = Path(folder) / SPEC_FILE
    text = read_text(path, "the spec a sweep folder keeps (written by sweep --out)",
                     MAX_JSON_BYTES)
    return SweepSpec.from_json(text, str(path))


def spec_name(spec: SweepSpec) -> str:
    """Tune's experiment name for the sweep (its name, safe as a folder name)."""
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in spec.name) or "sweep"
