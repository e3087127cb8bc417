"""Ship a trained actor: the numpy policy file, the JSON that says how it was made.

The agent does no evaluation of its own: the command layer measures the
policy (`evaluation.runner.paper_iso_e`) and hands the numbers in. The two files are
one pair, replaced as a whole (`controllers.policy_pair`).
"""

from __future__ import annotations

import datetime
import json
import os
import platform
from pathlib import Path

from ...controllers.policy import PRETRAINED_NAME
from ...controllers.policy_pair import write_policy_pair
from .validation import PAPER_CLAIMS


def command_line(args) -> str:
    """The `suspensionlab train` command that reproduces a run, from its parsed arguments."""
    parts = ["suspensionlab", "train"]
    if args.resume is not None:
        parts += ["--resume", str(args.resume)]
    for flag in ("preset", "seed", "out", "episodes", "envs", "minutes", "steps"):
        value = getattr(args, flag)
        if value is not None and not (flag == "out" and args.resume is not None):
            parts += [f"--{flag}", str(value)]
    for item in args.set:
        parts += ["--set", item]
    if args.export is not None:
        parts += ["--export", str(args.export)]
    return " ".join(parts)


def write_pretrained(trainer, result, out_dir: str | Path, evaluation: dict,
                     command: str | None = None, total_wall_s: float | None = None) -> dict:
    """Write ``out_dir/pretrained.safetensors`` (the best actor) and ``pretrained.json``,
    as one pair (`controllers.policy_pair.write_policy_pair`: the old pair or the new one
    after an error or a kill).

    Parameters
    ----------
    trainer : Trainer
        The finished trainer (its config and run folder).
    result : TrainResult
        What `Trainer.train` returned.
    out_dir : path
        Usually ``src/suspensionlab/data/pretrained``.
    evaluation : dict
        The policy's paper ISO E numbers (`evaluation.runner.paper_iso_e`).
    command : str, optional
        The command that made the run, recorded verbatim.
    total_wall_s : float, optional
        Wall-clock of the whole command up to the export, setup included [s].

    Returns
    -------
    dict
        The JSON's content (with the policy file's sha256).
    """
    import torch

    c = trainer.config
    info = {
        "name": PRETRAINED_NAME,
        "command": command,
        "preset": c.preset,
        "seed": c.seed,
        "reward": c.reward if c.reward == "paper" else f"{c.reward} (w_v={c.w_v}, w_a={c.w_a})",
        "observation": trainer.env_config.observation,
        "train_wall_clock_s": round(result.wall_s, 2),
        "command_wall_clock_s": None if total_wall_s is None else round(total_wall_s, 2),
        "stopped_by": result.stopped_by,
        "episodes": result.episodes,
        "env_steps": result.env_steps,
        "grad_steps": result.grad_steps,
        "best_episode": result.best_episode,
        "validation": {"roads": c.validation_roads, "seeds": "seeds.validation_seeds",
                       "select_on": c.select_on, "score": result.best_score,
                       "velocity_pct": result.best_metrics.get("velocity"),
                       "acceleration_pct": result.best_metrics.get("acceleration")},
        "evaluation": evaluation,
        "paper_claims_iso_e": {"velocity_pct": PAPER_CLAIMS["velocity"],
                               "acceleration_pct": PAPER_CLAIMS["acceleration"]},
        "config": json.loads(c.to_json()),
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                    "torch": torch.__version__, "torch_threads": c.torch_threads,
                    "load_average_1_5_15_min": [round(v, 2) for v in os.getloadavg()]},
        "date": datetime.date.today().isoformat(),
    }
    meta = {"trainer": "suspensionlab.agents.ddpg", "preset": c.preset, "seed": str(c.seed),
            "episode": str(result.best_episode), "command": command or "",
            "evaluation": json.dumps({k: evaluation[k] for k in ("velocity_pct",
                                                                 "acceleration_pct")})}
    return write_policy_pair(out_dir, PRETRAINED_NAME, result.policy.to_bytes(meta), info)
