"""Ship an APG actor as ``pretrained-preview``: the policy file and the JSON of how it was made.

The agent does no evaluation of its own: the command layer measures the policy on the
paper protocol (`evaluation.runner.paper_table`) and hands the numbers in. The two files
are one pair, replaced as a whole (`controllers.policy_pair`).
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import os
import platform
from pathlib import Path

from ...controllers.policy import PRETRAINED_PREVIEW_NAME
from ...controllers.policy_pair import write_policy_pair
from ...roads.paper import PAPER_DT, SEED_TABLE_II
from ...rollout import observations
from ..ddpg import checkpoint as ckpt
from .config import PRESETS, APGConfig
from .trainer import CHECKPOINT_FILE, TRAINER, APGTrainer, TrainResult, load_config


def training_command(trainer: APGTrainer) -> str:
    """The `suspensionlab train` command that makes the trainer's run from scratch: its
    preset and seed, and ``--set`` for every field that differs from the preset's."""
    return command_of(trainer.config, trainer.run_dir)


def command_of(c: APGConfig, run_dir: Path | None) -> str:
    """`training_command` of a config and run folder."""
    base = PRESETS.get(c.preset, APGConfig())
    parts = ["suspensionlab", "train", "--preset", c.preset, "--seed", str(c.seed)]
    for f in dataclasses.fields(c):
        value = getattr(c, f.name)
        if f.name not in ("preset", "seed") and value != getattr(base, f.name):
            shown = json.dumps(list(value)) if isinstance(value, tuple) else str(value)
            parts += ["--set", f"{f.name}={shown}"]
    if run_dir is not None:
        parts += ["--out", str(run_dir)]
    return " ".join(parts)


def warm_start_chain(config: APGConfig) -> dict | None:
    """The runs a warm-started config starts from (`APGConfig.init_from`), newest first:
    each one's folder, training command, iterations run (of its config's), best iteration,
    CPU and wall-clock, and its own warm start. None without a warm start."""
    if config.init_from is None:
        return None
    run_dir = Path(config.init_from)
    state = ckpt.load_newest_checkpoint(run_dir / CHECKPOINT_FILE, set_aside=False)[0]
    saved = load_config(run_dir)
    return {"run": str(run_dir),
            "train_command": command_of(saved, run_dir),
            "iterations_run": int(state["iteration"]), "iterations": saved.iterations,
            "best_iteration": int(state["best"]["iteration"]),
            "best_score": float(state["best"]["score"]),
            "cpu_s": round(float(state["cpu_s"]), 2), "wall_s": round(float(state["wall_s"]), 2),
            "warm_start": warm_start_chain(saved)}


def write_pretrained_preview(trainer: APGTrainer, result: TrainResult, out_dir: str | Path,
                             policy: bytes, evaluation: dict, command: str | None = None,
                             check: dict | None = None,
                             name: str = PRETRAINED_PREVIEW_NAME) -> dict:
    """Write ``out_dir/<name>.safetensors`` (`policy`) and ``<name>.json``, its provenance,
    as one pair (`controllers.policy_pair.write_policy_pair`: the old pair or the new one
    after an error or a kill).

    Parameters
    ----------
    trainer : APGTrainer
        The finished trainer.
    result : TrainResult
        What `APGTrainer.train` returned.
    out_dir : path
        Usually ``src/suspensionlab/data/pretrained``.
    policy : bytes
        The policy file (`policy_bytes`).
    evaluation : dict
        The policy file's Table II cells (`evaluation.runner.paper_table` of the policy
        the bytes hold, `controllers.policy.policy_from_bytes`).
    command : str, optional
        The command that exported it, recorded verbatim (with ``train_command``, the one
        that trains the run from scratch).
    check : dict, optional
        The same cells at a small K (`paper_table` with k = 2), for a quick reproduction.

    Returns
    -------
    dict
        The JSON's content (with the policy file's sha256).
    """
    import torch

    c = trainer.config
    n_ahead = observations.preview_length(c.observation)
    info = {
        "name": name,
        "command": command,
        "train_command": training_command(trainer),
        "warm_start": warm_start_chain(c),
        "trainer": TRAINER,
        "preset": c.preset,
        "seed": c.seed,
        "observation": c.observation,
        "preview_samples": n_ahead,
        "preview_horizon_s": round(n_ahead * PAPER_DT, 6),
        "preview": "error-free, one control step apart (PreviewModel())",
        "loss": (f"{c.w_v}·mean|ẋ_b|/P + {c.w_a}·mean|ẍ_b| true time/P + "
                 f"{c.w_sampled}·mean|ẍ_b| sampled/P over {c.roads} fresh paper class-"
                 f"{c.road_class} roads per iteration"),
        "iterations": result.iterations,
        "stopped_by": result.stopped_by,
        "train_wall_clock_s": round(result.wall_s, 2),
        "train_cpu_s": round(result.cpu_s, 2),
        "best_iteration": result.best_iteration,
        "validation": {"roads": c.validation_roads, "seeds": "roads.seeds.validation_seeds",
                       "select_on": c.select_on, "score": result.best_score,
                       "change_pct": result.best_change},
        "evaluation": evaluation,
        "check": check,
        "seed_table_ii": SEED_TABLE_II,
        "config": json.loads(c.to_json()),
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                    "torch": torch.__version__, "torch_threads": c.torch_threads,
                    "load_average_1_5_15_min": [round(v, 2) for v in os.getloadavg()]},
        "date": datetime.date.today().isoformat(),
    }
    return write_policy_pair(out_dir, name, policy, info)


def policy_bytes(trainer: APGTrainer, result: TrainResult, command: str | None = None) -> bytes:
    """The shipped policy file's bytes: the best actor, float32, with the trainer's
    metadata; evaluate the policy they hold, not the float64 actor, for the JSON."""
    return result.policy.to_bytes({**trainer.metadata(), "command": command or ""})
