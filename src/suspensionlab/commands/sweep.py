"""`suspensionlab sweep`: train and evaluate a grid or random space of configurations on Ray.

No Ray or torch at import time: everything heavy is imported inside `run`.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from ..common.validation import InputError, require


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", nargs="?", default=None,
                   help="the sweep file (TOML; examples/sweep_fast.toml)")
    p.add_argument("--out", default=None, help="sweep folder to create, e.g. sweeps/NAME")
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


def _export(summary: dict, out: Path) -> None:
    best = summary.get("best_trial")
    require(best is not None, "--export", str(out), "a sweep with at least one result")
    trial = next(r for r in summary["results"] if r["key"] == best)
    out.mkdir(parents=True, exist_ok=True)
    from ..common.files import atomic_write_bytes

    info = {"name": "pretrained", "sweep": summary["name"], "trainer": summary["trainer"],
            "preset": summary["preset"], "configuration": trial["group"],
            "params": trial["params"], "select": summary["select"],
            "evaluation": {"protocol": summary["protocol"], "k": summary["k"],
                           "metrics": trial["metrics"]},
            "train_wall_clock_s": trial["wall_s"]}
    if trial.get("policy"):
        shutil.copyfile(trial["policy"], out / "pretrained.safetensors.tmp")
        (out / "pretrained.safetensors.tmp").replace(out / "pretrained.safetensors")
    atomic_write_bytes(out / "pretrained.json", (json.dumps(info, indent=2) + "\n").encode())


def run(args: argparse.Namespace) -> int:
    from ..common.files import check_output_folder
    from ..common.lock import RunLock
    from ..sweep.runner import SPEC_FILE, import_ray, run_sweep
    from ..sweep.spec import SweepSpec, load_spec

    if args.resume is not None:
        require(args.file is None and args.out is None, "--resume", args.resume,
                "given without a sweep file or --out (the sweep's file is in its folder)")
        out = Path(args.resume)
        require((out / SPEC_FILE).is_file(), "--resume", str(out),
                f"a sweep folder (with {SPEC_FILE})")
        spec = SweepSpec.from_json((out / SPEC_FILE).read_text())
    else:
        require(args.file is not None, "file", None, "a sweep file (or --resume DIR)")
        require(args.out is not None, "--out", None, "a sweep folder (or --resume DIR)")
        spec = load_spec(args.file)
        out = Path(args.out)
        check_output_folder(out, "--out")
        if (out / SPEC_FILE).exists():
            raise InputError(f"--out = {str(out)!r}: holds a sweep already; resume it with "
                             f"--resume {out} or choose another folder")
    if args.export is not None:
        check_output_folder(args.export, "--export")
    require(args.cpus is None or args.cpus >= 1, "--cpus", args.cpus, "an integer >= 1")
    import_ray()                       # says how to install Ray before any work
    with RunLock(out, create=args.resume is None,
                 field="--resume" if args.resume is not None else "--out"):
        summary = run_sweep(spec, out, address=args.address, resume=args.resume is not None,
                            cpus=args.cpus)
    from ..sweep.results import table

    print(table(summary))
    print(f"{summary['trials']} trials; sweep folder: {out} (results.txt, results.json, "
          "results.png, trials/)")
    if args.export is not None:
        _export(summary, Path(args.export))
        print(f"exported the best trial ({summary['best_trial']}, {summary['best']}) to "
              f"{args.export}", file=sys.stdout)
    return 0


COMMANDS = {"sweep": ("train and evaluate a grid or random space of configurations on Ray "
                      "Tune (seeds aggregated)", add_arguments, run)}
