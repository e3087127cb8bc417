"""The best configuration of a sweep, shipped: ``pretrained.safetensors`` and its JSON.

Both files are written by `common.files.atomic_write_bytes`, as every other writer of
the tool writes: a symlink in the folder is written through (its target updated, the
link kept), a crash leaves each file old or new. The policy is read from the trial's
run folder by `common.reading` (a regular file, size capped).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..common.files import atomic_write_bytes
from ..common.limits import memory_limit
from ..common.reading import read_regular_file
from ..common.validation import require

POLICY_FILE = "pretrained.safetensors"
INFO_FILE = "pretrained.json"


def export_best(summary: dict[str, Any], out: str | Path) -> dict[str, Any]:
    """Write the best trial's policy (DDPG) and its JSON into folder `out`.

    Parameters
    ----------
    summary : dict
        What `runner.run_sweep` returned (with ``"results"``).
    out : str or Path
        The folder (created if missing).

    Returns
    -------
    dict
        The JSON's content: the sweep, the configuration, its params and metrics.
    """
    best = summary.get("best_trial")
    require(best is not None, "--export", str(out), "a sweep with at least one result")
    trial = next(r for r in summary["results"] if r["key"] == best)
    out = Path(out)
    info = {"name": "pretrained", "sweep": summary["name"], "trainer": summary["trainer"],
            "preset": summary["preset"], "configuration": trial["group"],
            "params": trial["params"], "select": summary["select"],
            "evaluation": {"protocol": summary["protocol"], "k": summary["k"],
                           "metrics": trial["metrics"]},
            "train_wall_clock_s": trial["wall_s"]}
    if trial.get("policy"):
        data = read_regular_file(trial["policy"], "the trial's policy file", memory_limit())
        atomic_write_bytes(out / POLICY_FILE, data)
    atomic_write_bytes(out / INFO_FILE, (json.dumps(info, indent=2) + "\n").encode())
    return info
