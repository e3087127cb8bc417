"""A car APG run folder (``suspensionlab train --preset apg-half|apg-full``): checkpoints,
resume, the exported policy pair.

A run folder holds::

    apg_car.json             the resolved `CarAPGConfig`
    checkpoint.pt            the newest checkpoint (every `checkpoint_every` iterations and
                             at the end; `agents.run_folder`, format
                             "suspensionlab-apg-car-checkpoint")
    checkpoint.prev.pt       the one before it, the fallback if the newest is damaged
    log.csv                  one row per iteration up to the newest checkpoint
    policy.safetensors       the actor of the newest checkpoint as an `MLPPolicy`
    .lock                    while a process writes the run

A checkpoint holds everything the next iteration reads: the actor with its input scale,
Adam's state, the passive RMS of iteration 0, the iteration (the roads, the randomisation
draws and the preview noise are functions of the seed and the iteration), so a resumed run
ends at the policy of the uninterrupted one, bit for bit. The budget is the iteration
count; CPU seconds are counted over resumes.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime
import io
import json
import os
import platform
import shlex
from pathlib import Path

from ...common.files import atomic_write_bytes
from ...common.limits import require_threads
from ...common.lock import RunLock
from ...common.validation import require
from ...controllers.names import PRETRAINED_FULL_NAME, PRETRAINED_HALF_NAME
from ...controllers.policy_pair import write_policy_pair
from .. import run_folder
from ..ddpg import checkpoint as ckpt
from .car_config import PRESETS, CarAPGConfig
from .cars import CAR_ROAD_STREAM, TRAINER, CarAPGTrainer

RUN = run_folder.CAR_APG
"""This trainer's run folder (`agents.run_folder`)."""
CONFIG_FILE = RUN.config_file
LOG_FILE = "log.csv"
POLICY_FILE = "policy.safetensors"
RUN_FILES = (CONFIG_FILE, run_folder.CHECKPOINT_FILE,
             ckpt.previous_path(run_folder.CHECKPOINT_FILE).name, LOG_FILE, POLICY_FILE)
"""The files the trainer writes in a run folder (their temp files are its own to remove)."""
SHIPPED = {"half": PRETRAINED_HALF_NAME, "full": PRETRAINED_FULL_NAME}
"""The shipped policy pair's name of each car (``--export``)."""


class CarRun:
    """A `CarAPGTrainer` that writes a run folder and resumes from it.

    Parameters
    ----------
    config : CarAPGConfig
    run_dir : path
    progress : bool
        Show a progress bar (`ddpg.logging.TrainBar`: iterations, the rate, the time left).
    """

    def __init__(self, config: CarAPGConfig, run_dir: str | Path, progress: bool = True
                 ) -> None:
        self.trainer = CarAPGTrainer(config)
        self.run_dir = Path(run_dir)
        self.progress = progress
        self.checkpointed: int | None = None
        """Iteration of the newest checkpoint this run wrote or resumed from (None: none)."""
        self.resume_notice: str | None = None
        """Set by `resume` when it fell back to the previous checkpoint: which and why."""
        self.resume_warning: str | None = None
        """Set by `resume` when the saved torch_threads exceed this machine's cores."""

    @property
    def config(self) -> CarAPGConfig:
        return self.trainer.config

    @property
    def iteration(self) -> int:
        return self.trainer.iteration

    @classmethod
    def new(cls, config: CarAPGConfig, run_dir: str | Path, progress: bool = True) -> CarRun:
        """A new run: `InputError` before any work if the folder holds a run already or the
        config asks for more threads than this machine has."""
        require_threads(config.torch_threads, "torch_threads")
        run_folder.refuse_taken(run_dir)
        return cls(config, run_dir, progress)

    @classmethod
    def resume(cls, run_dir: str | Path, iterations: int | None = None,
               progress: bool = True) -> CarRun:
        """The run in `run_dir` from its newest valid checkpoint (from the start with its
        saved config if it has none); `iterations` may extend it, every other setting is the
        saved one's."""
        run_dir = Path(run_dir)
        config = run_folder.read_config(run_dir, RUN, CarAPGConfig.from_dict)
        if iterations is not None:
            config = dataclasses.replace(config, iterations=iterations)

        def restored(state: dict) -> CarRun:
            run = cls(config, run_dir, progress)
            run.trainer.load_state(state)       # a fresh trainer per file: none half-loaded
            run.checkpointed = run.iteration
            return run

        run, notice = run_folder.resume(run_dir, RUN, RUN_FILES, restored,
                                        sync=lambda r: r.write_outputs())
        if run is None:
            run = cls(config, run_dir, progress)
        run.resume_notice = notice
        run.resume_warning = run_folder.threads_notice(config.torch_threads, run_dir, RUN)
        return run

    def train(self, until: int | None = None) -> list[dict]:
        """Iterate to `config.iterations` (or, with `until`, stop after that iteration,
        checkpointed, as an interrupted run would); the log rows."""
        from ..ddpg.logging import TrainBar

        t, c = self.trainer, self.config
        end = c.iterations if until is None else min(until, c.iterations)
        with RunLock(self.run_dir):
            if not (self.run_dir / CONFIG_FILE).exists():
                run_folder.write_config(self.run_dir, RUN, c.to_json() + "\n")
            bar = TrainBar(c.iterations, t.iteration, None, t.cpu_s,
                           f"train {c.preset or 'car APG'}", self.progress, unit="it")
            try:
                while t.iteration < end:
                    row = t.step()
                    if t.iteration % c.checkpoint_every == 0 or t.iteration >= end:
                        self.checkpoint()
                    bar.update(t.iteration, t.cpu_s, f"loss {row['loss']:.4f}, "
                               f"{row['cpu_s']:.0f} CPU-s")
            finally:
                bar.close()
        return list(t.rows)

    def checkpoint(self) -> None:
        """The checkpoint, then the log and the policy file that go with it."""
        run_folder.save_checkpoint(self.run_dir, RUN, self.trainer.state())
        self.checkpointed = self.iteration
        self.write_outputs()

    def write_outputs(self) -> None:
        """The log and the policy file of the trainer's state (on resume: those a kill left
        ahead of the checkpoint restored are rewritten)."""
        rows = self.trainer.rows
        names = sorted({k for r in rows for k in r}, key=lambda k: (k != "iteration", k))
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=names, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        atomic_write_bytes(self.run_dir / LOG_FILE, buf.getvalue().encode())
        policy = self.trainer.policy(f"apg-{self.config.vehicle}")
        atomic_write_bytes(self.run_dir / POLICY_FILE, policy.to_bytes(self.metadata()))

    def metadata(self, command: str | None = None) -> dict[str, str]:
        """The policy file's metadata: trainer, preset, seed, iteration, CPU-s, config."""
        c, t = self.config, self.trainer
        return {"trainer": TRAINER, "preset": str(c.preset), "seed": str(c.seed),
                "iteration": str(t.iteration), "cpu_s": f"{t.cpu_s:.1f}",
                "config": c.to_json(), **({"command": command} if command else {})}

    def export(self, out_dir: str | Path, command: str | None = None) -> dict:
        """Write the car's shipped pair (``pretrained-half`` or ``pretrained-full``:
        `SHIPPED`) in `out_dir` as a whole (`controllers.policy_pair`), the JSON with the
        provenance: the command that makes the run from scratch, the command run, config,
        seed, budget, CPU-s, machine and date. Returns the JSON written."""
        import torch

        c, t = self.config, self.trainer
        name = SHIPPED[c.vehicle]
        info = {
            "name": name, "vehicle": c.vehicle, "trainer": TRAINER, "preset": c.preset,
            "train_command": (training_command(c, self.run_dir) if c.preset in PRESETS
                              else None), "command": command,
            "config": json.loads(c.to_json()), "seed": c.seed, "iterations": t.iteration,
            "budget": budget(c, t.iteration), "train_cpu_s": round(t.cpu_s, 1),
            "training_roads": f"agents.apg.cars.training_roads: entropy [seed, "
                              f"{CAR_ROAD_STREAM}, iteration, i], disjoint from every "
                              "evaluation and validation seed",
            "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                        "torch": torch.__version__, "torch_threads": c.torch_threads,
                        "load_average_1_5_15_min": [round(v, 2) for v in os.getloadavg()]},
            "date": datetime.date.today().isoformat(),
        }
        data = t.policy(name).to_bytes(self.metadata(command))
        return write_policy_pair(out_dir, name, data, info)


def budget(config: CarAPGConfig, iterations: int) -> str:
    """The run's budget in words (iterations, roads, steps, sub-steps, cloning)."""
    c = config
    text = (f"{iterations} iterations x {c.roads} training roads x {c.steps} steps "
            f"({c.substeps} road samples per step)")
    if c.init_law is not None:
        text += (f", after behaviour cloning of the car's {c.init_law} on the roads of "
                 f"iterations 0-{c.init_iterations - 1} ({c.init_epochs} Adam steps)")
    if c.randomised:
        text += f", domain randomisation over {c.groups} group(s) per iteration"
    return text


def training_command(config: CarAPGConfig, run_dir: Path | None = None) -> str:
    """The `suspensionlab train` command that makes a run of `config` from scratch: its
    preset and seed, and ``--set`` for every field that differs from the preset's."""
    require(config.preset in PRESETS, "preset", config.preset,
            f"one of {', '.join(PRESETS)} (a config from a preset)")
    base = PRESETS[config.preset]
    parts = ["suspensionlab", "train", "--preset", config.preset, "--seed", str(config.seed)]
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if f.name in ("preset", "seed") or value == getattr(base, f.name):
            continue
        if dataclasses.is_dataclass(value):
            value = dataclasses.asdict(value)
        parts += ["--set", f"{f.name}={value!r}" if not isinstance(value, str)
                  else f"{f.name}={value}"]
    if run_dir is not None:
        parts += ["--out", str(run_dir)]
    return shlex.join(parts)
