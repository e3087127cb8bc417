"""`suspensionlab sweep`: train and evaluate a grid or random space of configurations on Ray.

No Ray or torch at import time: everything heavy is imported inside `run`.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..common.validation import InputError, require
from .options import add_out, add_progress, print_written, written_since


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", nargs="?", default=None,
                   help="the sweep file (TOML; examples/sweep_fast.toml)")
    add_out(p, "sweep folder to create, e.g. sweeps/NAME", metavar="DIR")
    p.add_argument("--resume", default=None, metavar="DIR",
                   help="continue the sweep in this folder; finished trials are not redone")
    p.add_argument("--address", default=None,
                   help="Ray cluster to join (default: RAY_ADDRESS, else Ray in this process)")
    p.add_argument("--cpus", type=int, default=None,
                   help="CPUs of the local Ray (default: one per core); e.g. 1 to run one "
                        "trial at a time beside another sweep")
    p.add_argument("--export", default=None, metavar="DIR",
                   help="write the best configuration's policy and its JSON to DIR "
                        "(DDPG: pretrained.safetensors and pretrained.json, as train --export)")
    add_progress(p, "no line per finished trial; Ray's own output is off either way")


def _kept(spec, out: Path, export: str | None) -> str:
    """What an interrupted sweep keeps (`common.interrupts`): its finished trials, and the
    command that continues it."""
    import shlex

    from ..sweep.runner import TRIALS_DIR
    from ..sweep.spec import trials
    from ..sweep.trial import RESULT_FILE

    keys = [t["key"] for t in trials(spec)]
    done = sum((out / TRIALS_DIR / k / RESULT_FILE).is_file() for k in keys)
    again = f"suspensionlab sweep --resume {shlex.quote(str(out))}" + (
        "" if export is None else f" --export {shlex.quote(export)}")
    return (f"kept {done} of {len(keys)} finished trials in {out} (an unfinished one resumes "
            f"from its last checkpoint); resume with: {again}")


def run(args: argparse.Namespace) -> int:
    from ..common.files import check_output_folder
    from ..common.interrupts import when_interrupted
    from ..common.lock import RunLock
    from ..sweep.export import export_best
    from ..sweep.runner import SPEC_FILE, check_cpus, import_ray, load_saved_spec, run_sweep
    from ..sweep.spec import load_spec

    if args.resume is not None:
        require(args.file is None and args.out is None, "--resume", args.resume,
                "given without a sweep file or --out (the sweep's file is in its folder)")
        out = Path(args.resume)
        require(out.is_dir(), "--resume", str(out), f"a sweep folder (with {SPEC_FILE})")
        try:
            spec = load_saved_spec(out)
        except FileNotFoundError:
            raise InputError(f"--resume = {str(out)!r}: no {SPEC_FILE} there; must be a sweep "
                             "folder") from None
    else:
        require(args.file is not None, "file", None, "a sweep file (or --resume DIR)")
        require(args.out is not None, "--out", None, "a sweep folder (or --resume DIR)")
        spec = load_spec(args.file)
        check_output_folder(args.out, "--out")
        out = Path(args.out)
        if (out / SPEC_FILE).exists():
            raise InputError(f"--out = {str(out)!r}: holds a sweep already; resume it with "
                             f"--resume {out} or choose another folder")
    if args.export is not None:
        from ..controllers.policy import PRETRAINED_NAME
        from ..controllers.policy_pair import check_pair

        check_output_folder(args.export, "--export")
        check_pair(args.export, PRETRAINED_NAME, "--export")
    require(args.cpus is None or args.cpus >= 1, "--cpus", args.cpus, "an integer >= 1")
    check_cpus(spec, args.address, args.cpus)
    import_ray()                       # says how to install Ray before any work
    since = time.time()
    when_interrupted(lambda: _kept(spec, out, args.export))
    with RunLock(out, create=args.resume is None,
                 field="--resume" if args.resume is not None else "--out"):
        summary = run_sweep(spec, out, address=args.address, resume=args.resume is not None,
                            cpus=args.cpus, progress=not args.no_progress)
    from ..sweep.results import table

    print(table(summary))
    print(f"{summary['trials']} trials")
    if args.export is not None:
        export_best(summary, args.export)
        print(f"exported the best trial ({summary['best_trial']}, {summary['best']})")
    folders = [out, *([Path(args.export)] if args.export is not None else [])]
    print_written(p for folder in folders for p in written_since(folder, since))
    return 0


COMMANDS = {"sweep": ("train and evaluate a grid or random space of configurations on Ray "
                      "Tune (seeds aggregated)", add_arguments, run)}
