"""The best configuration of a sweep, shipped: ``pretrained.safetensors`` and its JSON.

The two files are one pair, replaced as a whole (`controllers.policy_pair`, as `train
--export` writes them): after an error or a SIGKILL the old pair or the new one, never
one policy beside another's JSON. A symlink in the folder is written through (its
target updated, the link kept), as every other writer of the tool writes. The policy is
read from the trial's run folder by `common.reading` (a regular file, size capped).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..common.limits import memory_limit
from ..common.reading import read_regular_file
from ..common.validation import require
from ..controllers.policy import PRETRAINED_NAME
from ..controllers.policy_pair import pair_names, write_policy_pair

POLICY_FILE, INFO_FILE = pair_names(PRETRAINED_NAME)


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
        The JSON's content: the sweep, the configuration, its params and metrics, the
        policy file's sha256 (None for a trial without a policy: the old policy file goes
        with the old pair).
    """
    best = summary.get("best_trial")
    require(best is not None, "--export", str(out), "a sweep with at least one result")
    trial = next(r for r in summary["results"] if r["key"] == best)
    info = {"name": PRETRAINED_NAME, "sweep": summary["name"], "trainer": summary["trainer"],
            "preset": summary["preset"], "configuration": trial["group"],
            "params": trial["params"], "select": summary["select"],
            "evaluation": {"protocol": summary["protocol"], "k": summary["k"],
                           "metrics": trial["metrics"]},
            "train_wall_clock_s": trial["wall_s"]}
    data = None
    if trial.get("policy"):
        data = read_regular_file(trial["policy"], "the trial's policy file", memory_limit())
    return write_policy_pair(out, PRETRAINED_NAME, data, info)
