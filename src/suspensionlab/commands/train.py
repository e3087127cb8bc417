"""`suspensionlab train`: train the DDPG agent (paper or a fast preset), the APG actors (the
quarter car's preview actor, the half and full car's), resume a run.

No torch at import time: everything heavy is imported inside `run`.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from ..agents.presets import PRESET_NAMES, trainer_of
from ..common.validation import InputError, require
from . import literal
from .options import add_out, add_progress, add_seed, print_written, written_since


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", choices=PRESET_NAMES, default=None,
                   help="paper: the seed's Table I (700 episodes, 1 env); fast: tuned for "
                        "wall-clock; fast-half, fast-full: fast on the half or full car; "
                        "fast-preview: fast with 0.5 s of road preview; apg-preview: the "
                        "1 s preview actor trained by analytic policy gradient through the "
                        "car (agents.apg; --set takes APGConfig fields); apg: the causal "
                        "actor by APG (beats the authors' actor in seconds); apg-half, apg-full: "
                        "the recipes of the shipped pretrained-half and pretrained-full, APG "
                        "on the half or full car (--set takes CarAPGConfig fields, e.g. "
                        "iterations=2, observation=state-preview:20, actuator_lag=[0,0.01]) "
                        "(default paper)")
    add_seed(p, "run seed (default 0)", default=None)
    add_out(p, "run folder to create, e.g. runs/NAME", metavar="DIR")
    p.add_argument("--resume", default=None, metavar="RUN",
                   help="continue the run in this folder from its last checkpoint")
    p.add_argument("--episodes", type=int, default=None,
                   help="trainer episodes (rounds of --envs parallel episodes)")
    p.add_argument("--envs", type=int, default=None, help="parallel envs")
    p.add_argument("--minutes", type=float, default=None,
                   help="wall-clock budget [min], counted over resumes: stop after the episode "
                        "that ends past it (the fast preset: 5)")
    p.add_argument("--steps", type=int, default=None, metavar="PER_EPISODE",
                   help="control steps in each episode, not the total: a run takes "
                        "--episodes × --envs × --steps env steps (default 1000, 10 s at the "
                        "paper's 0.01 s)")
    p.add_argument("--until", type=int, default=None, metavar="ITERATION",
                   help="APG runs (quarter and car): stop after this iteration, "
                        "checkpointed, as an interrupted run would (the learning-rate "
                        "schedule still spans --set iterations; --resume continues it)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override any DDPGConfig field, e.g. --set batch_size=256 (repeatable)")
    p.add_argument("--export", default=None, metavar="DIR",
                   help="at the end, write DIR/pretrained.safetensors and pretrained.json "
                        "(best actor, the command, and its 50-road paper ISO E evaluation); "
                        "apg-preview: pretrained-preview.*; apg-half, apg-full: "
                        "pretrained-half.* or pretrained-full.* (the actor, the command, "
                        "config, seed, budget and CPU-s)")
    add_progress(p)


def parse_set(items: list[str], config_class=None) -> dict:
    """``--set FIELD=VALUE`` items → {field: value}; `InputError` for an unknown field.

    VALUE is read as a Python literal (``256``, ``1e-3``, ``[32, 32]``, ``None``) and
    otherwise kept as text; ``true``/``false`` (any case) are booleans. Types and ranges
    are checked by the config class (`DDPGConfig` unless `config_class` is given, e.g.
    `APGConfig`).
    """
    if config_class is None:
        from ..agents.ddpg.presets import DDPGConfig as config_class

    names = {f.name for f in dataclasses.fields(config_class)}
    out: dict = {}
    for item in items:
        key, sep, text = str(item).partition("=")
        key, text = key.strip(), text.strip()
        require(bool(sep) and key in names, "--set", item,
                f"FIELD=VALUE with FIELD one of {', '.join(sorted(names))}")
        out[key] = literal(text)
    return out


def _overrides(args: argparse.Namespace) -> dict:
    """Config field overrides from --episodes/--envs/--steps/--minutes/--seed and --set."""
    out = parse_set(args.set)
    for flag in ("seed", "episodes", "envs", "steps", "minutes"):
        value = getattr(args, flag)
        if value is not None:
            out[flag] = value
    return out


def _config(args: argparse.Namespace):
    """The new run's config, type- and range-checked (errors name the field) and sized."""
    from ..agents.ddpg.presets import check_size, preset

    config = preset(args.preset or "paper", **_overrides(args))
    check_size(config)
    return config


def run_kind(args: argparse.Namespace):
    """The trainer of the run (`agents.run_folder.RunKind`): the resumed folder's, or the
    preset's."""
    from ..agents import run_folder

    if args.resume is not None:
        return run_folder.kind_of(args.resume) or run_folder.DDPG
    trainer = trainer_of(args.preset or "paper")
    return next(k for k in run_folder.KINDS if k.trainer == trainer)


def _kept(args: argparse.Namespace, run_dir: Path, trainer=None) -> str:
    """What an interrupted train keeps (`common.interrupts`): the run folder up to its
    newest checkpoint, and the command that continues it."""
    import shlex

    from ..agents import run_folder

    again = f"suspensionlab train --resume {shlex.quote(str(run_dir))}" + (
        f" --export {shlex.quote(args.export)}" if args.export is not None else "")
    kind = run_folder.kind_of(run_dir)
    apg = hasattr(trainer, "iteration") or (trainer is None and kind is not None
                                            and kind.unit == "iteration")
    unit, total = ("iteration", "iterations") if apg else ("episode", "episodes")
    done = getattr(trainer, "checkpointed", None)
    if done is None and trainer is not None and kind is not None:
        done = _on_disk(run_dir, kind)      # the signal came between a save and its record
    if done is not None:
        return (f"kept {run_dir} up to its checkpoint of {unit} {done} of "
                f"{getattr(trainer.config, total)}; resume with: {again}")
    if kind is not None:
        return (f"kept {run_dir} with its config, no checkpoint yet ({unit} 0); resume "
                f"with: {again}")
    return "nothing kept (no run started); run the command again"


def _on_disk(run_dir: Path, kind) -> int | None:
    """The counter of the run folder's newest valid checkpoint (None: none readable)."""
    from ..agents import run_folder

    try:
        found = run_folder.load_newest(run_dir, kind)
        return None if found is None else int(found[0][kind.unit])
    except Exception:               # noqa: BLE001 - a describer must not fail
        return None


def run(args: argparse.Namespace) -> int:
    from ..agents import run_folder
    from ..common.files import check_output_folder
    from ..common.interrupts import when_interrupted
    from ..common.lock import RunLock

    t_start = time.perf_counter()
    if args.resume is not None:
        run_dir = Path(args.resume)
        require(args.out is None or Path(args.out) == run_dir, "--out", args.out,
                f"omitted or equal to --resume ({run_dir})")
        fixed = [f"--{k}" for k in ("preset", "seed", "envs", "steps")
                 if getattr(args, k) is not None] + (["--set"] if args.set else [])
        require(not fixed, "--resume", " ".join(fixed),
                "combined only with --episodes, --minutes, --until, --export (the run's "
                "config is fixed)")
        require(run_dir.is_dir(), "--resume", str(run_dir), "an existing run folder")
    else:
        require(args.out is not None, "--out", None, "a run folder (or use --resume RUN)")
        check_output_folder(args.out, "--out")
        run_dir = Path(args.out)
    kind = run_kind(args)
    if args.export is not None:
        from ..controllers.policy import PRETRAINED_NAME, PRETRAINED_PREVIEW_NAME
        from ..controllers.policy_pair import check_pair

        check_output_folder(args.export, "--export")
        if kind is not run_folder.CAR_APG:   # the car's pair is named by its vehicle: later
            shipped = PRETRAINED_PREVIEW_NAME if kind is run_folder.APG else PRETRAINED_NAME
            check_pair(args.export, shipped, "--export")
    created = not run_dir.exists()
    when_interrupted(lambda: _kept(args, run_dir))
    lock = RunLock(run_dir, create=args.resume is None,
                   field="--resume" if args.resume is not None else "--out")
    try:
        with lock:              # claimed before anything is read or written: one writer
            if lock.stale_notice():
                print(f"NOTICE: {lock.stale_notice()}", file=sys.stderr)
            return RUNNERS[kind.trainer](args, run_dir, t_start)
    except (InputError, KeyboardInterrupt):
        if created and run_dir.is_dir() and not any(run_dir.iterdir()):
            run_dir.rmdir()     # leave no empty folder behind (bad input, an early interrupt)
        raise


def _run_ddpg(args: argparse.Namespace, run_dir: Path, t_start: float) -> int:
    """The DDPG trainer (`agents.ddpg`): a new run of a DDPG preset, or a resumed one."""
    from ..agents import run_folder
    from ..agents.ddpg import best
    from ..agents.ddpg.trainer import Trainer
    from ..common.interrupts import when_interrupted

    require(args.until is None, "--until", args.until,
            "omitted for the DDPG trainer (use --episodes or --minutes)")
    since = time.time()
    progress = not args.no_progress
    best.check(run_dir, "--resume" if args.resume is not None else "--out")
    if args.resume is not None:
        trainer = Trainer.resume(run_dir, episodes=args.episodes, minutes=args.minutes,
                                 progress=progress)
        if trainer.resume_notice:
            print(f"NOTICE: {trainer.resume_notice}", file=sys.stderr)
        if trainer.resume_warning:
            print(f"WARNING: {trainer.resume_warning}", file=sys.stderr)
        print(f"resuming {run_dir} at episode {trainer.episode} of {trainer.config.episodes}")
    else:
        run_folder.refuse_taken(run_dir)
        trainer = Trainer(_config(args), run_dir, progress=progress)
    when_interrupted(lambda: _kept(args, run_dir, trainer))
    result = trainer.train()
    c = trainer.config
    from ..agents.ddpg.trainer import CURVE_FILE
    from ..evaluation.plots import reward_curve

    reward_curve(result.rows, run_dir / CURVE_FILE, title=f"DDPG {c.preset}, seed {c.seed}")
    m = result.best_metrics
    print(f"{result.episodes} episodes × {c.envs} envs ({result.env_steps:,} env steps, "
          f"{result.grad_steps:,} gradient steps) in {result.wall_s:.1f} s, stopped by "
          f"{result.stopped_by}")
    print(f"best actor: episode {result.best_episode}, validation on {c.validation_roads} roads "
          f"mean |ẋ_b| {m.get('velocity', float('nan')):+.2f} %, mean |ẍ_b| "
          f"{m.get('acceleration', float('nan')):+.2f} %, seat a_w "
          f"{m.get('seat', float('nan')):+.2f} %, RMS deflection "
          f"{m.get('deflection', float('nan')):+.2f} % vs passive")
    if args.export is not None:
        from ..agents.ddpg.export import command_line, write_pretrained
        from ..evaluation.runner import paper_iso_e

        info = write_pretrained(trainer, result, args.export, paper_iso_e(result.policy),
                                command=command_line(args),
                                total_wall_s=time.perf_counter() - t_start)
        ev = info["evaluation"]
        print(f"exported to {args.export}: paper ISO E, {ev['roads']} evaluation roads: mean "
              f"|ẋ_b| {ev['velocity_pct']:+.2f} %, mean |ẍ_b| {ev['acceleration_pct']:+.2f} %")
    _print_written(args, run_dir, since)
    return 0


def _print_written(args: argparse.Namespace, run_dir: Path, since: float) -> None:
    """The files the run wrote in its folder (tb/ once) and in --export's."""
    folders = [run_dir, *([Path(args.export)] if args.export is not None else [])]
    print_written(p for folder in folders for p in written_since(folder, since))


def _run_apg(args: argparse.Namespace, run_dir: Path, t_start: float) -> int:
    """The APG trainer (`agents.apg`): a new run of an APG preset, or a resumed one."""
    from ..agents import run_folder
    from ..agents.apg.config import preset
    from ..agents.apg.trainer import APGTrainer
    from ..common.interrupts import when_interrupted

    since = time.time()
    bad = [f"--{k}" for k in ("episodes", "envs", "steps") if getattr(args, k) is not None]
    until = args.until
    require(until is None or (isinstance(until, int) and until >= 1), "--until", until,
            "an iteration >= 1")
    require(not bad, " ".join(bad), "given", "omitted for the APG trainer (use --set "
            "iterations=N, --set roads=N, --set steps=N)")
    progress = not args.no_progress
    if args.resume is not None:
        trainer = APGTrainer.resume(run_dir, minutes=args.minutes, progress=progress)
        if trainer.resume_notice:
            print(f"NOTICE: {trainer.resume_notice}", file=sys.stderr)
        if trainer.resume_warning:
            print(f"WARNING: {trainer.resume_warning}", file=sys.stderr)
        print(f"resuming {run_dir} at iteration {trainer.iteration} of "
              f"{trainer.config.iterations}")
    else:
        run_folder.refuse_taken(run_dir)
        from ..agents.apg.config import APGConfig
        from ..common.limits import require_threads

        overrides = parse_set(args.set, APGConfig)
        for flag in ("seed", "minutes"):
            if getattr(args, flag) is not None:
                overrides[flag] = getattr(args, flag)
        config = preset(args.preset, **overrides)
        require_threads(config.torch_threads, "torch_threads")
        trainer = APGTrainer(config, run_dir, progress=progress)
    when_interrupted(lambda: _kept(args, run_dir, trainer))
    require(until is None or until > trainer.iteration, "--until", until,
            f"an iteration after the run's current one ({trainer.iteration})")
    result = trainer.train(until=until)
    ch = result.best_change
    print(f"{result.iterations} iterations in {result.wall_s:.1f} s ({result.cpu_s:.1f} CPU-s), "
          f"stopped by {result.stopped_by}")
    print(f"best actor: iteration {result.best_iteration}, validation on "
          f"{trainer.config.validation_roads} roads: mean |ẋ_b| "
          f"{ch.get('mean_abs_v_b', float('nan')):+.2f} %, mean |ẍ_b| "
          f"{ch.get('mean_abs_a_b', float('nan')):+.2f} % (true time) vs passive")
    if args.export is not None:
        from ..agents.apg.export import policy_bytes, write_pretrained_preview
        from ..agents.ddpg.export import command_line
        from ..controllers.policy import PRETRAINED_PREVIEW_NAME, policy_from_bytes
        from ..evaluation.runner import paper_table

        command = command_line(args)
        data = policy_bytes(trainer, result, command)
        shipped = policy_from_bytes(data, Path(args.export) / f"{PRETRAINED_PREVIEW_NAME}"
                                    ".safetensors", name=PRETRAINED_PREVIEW_NAME)  # float32
        info = write_pretrained_preview(trainer, result, args.export, data,
                                        paper_table(shipped), command,
                                        check=paper_table(shipped, k=2))
        iso = info["evaluation"]["scenarios"]["iso_E"]
        print(f"exported to {args.export}: paper ISO E, {info['evaluation']['roads']} roads: "
              + ", ".join(f"{k} {v:+.2f} %" for k, v in iso.items()))
    _print_written(args, run_dir, since)
    return 0


def _run_car_apg(args: argparse.Namespace, run_dir: Path, t_start: float) -> int:
    """The car APG trainer (`agents.apg.car_run`): a new run of apg-half or apg-full, or a
    resumed one."""
    from ..agents.apg.car_config import CarAPGConfig, preset
    from ..agents.apg.car_run import SHIPPED, CarRun
    from ..common.interrupts import when_interrupted
    from ..controllers.policy_pair import check_pair

    since = time.time()
    bad = [f"--{k}" for k in ("episodes", "envs", "steps", "minutes")
           if getattr(args, k) is not None]
    require(not bad, " ".join(bad), "given", "omitted for the car APG trainer (its budget "
            "is iterations: --set iterations=N; --set roads=N, --set steps=N)")
    until = args.until
    require(until is None or (isinstance(until, int) and until >= 1), "--until", until,
            "an iteration >= 1")
    progress = not args.no_progress
    if args.resume is not None:
        run = CarRun.resume(run_dir, progress=progress)
    else:
        overrides = parse_set(args.set, CarAPGConfig)
        if args.seed is not None:
            overrides["seed"] = args.seed
        run = CarRun.new(preset(args.preset, **overrides), run_dir, progress=progress)
    if args.export is not None:                 # before any work: the pair can be replaced
        check_pair(args.export, SHIPPED[run.config.vehicle], "--export")
    if args.resume is not None:
        if run.resume_notice:
            print(f"NOTICE: {run.resume_notice}", file=sys.stderr)
        if run.resume_warning:
            print(f"WARNING: {run.resume_warning}", file=sys.stderr)
        print(f"resuming {run_dir} at iteration {run.iteration} of {run.config.iterations}")
    when_interrupted(lambda: _kept(args, run_dir, run))
    require(until is None or until > run.iteration, "--until", until,
            f"an iteration after the run's current one ({run.iteration})")
    rows = run.train(until=until)
    t = run.trainer
    last = rows[-1] if rows else {}
    print(f"{t.iteration} of {run.config.iterations} iterations in {t.cpu_s:.1f} CPU-s; last "
          f"loss {last.get('loss', float('nan')):.4f}, seat a_w "
          f"{last.get('seat_ratio', float('nan')):.3f} × passive on its roads")
    if args.export is not None:
        from ..agents.ddpg.export import command_line

        info = run.export(args.export, command_line(args))
        print(f"exported to {args.export}: {info['name']} ({info['budget']}, "
              f"{info['train_cpu_s']} CPU-s)")
    _print_written(args, run_dir, since)
    return 0


RUNNERS = {"suspensionlab.agents.ddpg": _run_ddpg, "suspensionlab.agents.apg": _run_apg,
           "suspensionlab.agents.apg.cars": _run_car_apg}
"""Trainer (`agents.presets.TRAINER_PRESETS`' keys) → its runner: (args, run folder, start
time) → exit status, under the run folder's lock."""

COMMANDS = {"train": ("train a policy: DDPG (the paper's or a fast preset) or APG "
                      "(apg-preview; apg-half, apg-full), or resume a run",
                      add_arguments, run)}
