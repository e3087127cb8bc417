"""The comfort frontier's DDPG runs: the grid of (preview horizon, reward weight, seed)
trained into one folder each (`evaluation.frontier.ddpg_run_id`), which
`evaluation.frontier.ddpg_points` then reads as frontier points."""

from __future__ import annotations

import sys
from pathlib import Path

from ..evaluation.frontier import ddpg_run_id, n_preview


def train_config(horizon: float, w_a: float, seed: int):
    """The DDPG config of a grid point: `FAST` (horizon 0) or `FAST_PREVIEW` at
    ``preview:N``, with that reward weight and seed; no wall-clock cap (the result then
    does not depend on the machine's load)."""
    from ..agents.ddpg.presets import preset

    if horizon == 0:
        return preset("fast", w_a=w_a, seed=seed, minutes=None)
    return preset("fast-preview", observation=f"preview:{n_preview(horizon)}", w_a=w_a,
                  seed=seed, minutes=None)


def train_grid(train_dir: str | Path, horizons, seeds, w_as, progress: bool = False,
               preview_w_as=None) -> list:
    """Train the grid's runs that have no summary yet (a run folder each, `ddpg_run_id`):
    horizon 0 at each of `w_as`, the preview horizons at each of `preview_w_as` (default
    `w_as`), seeds innermost; an interrupted run is resumed."""
    from tqdm import tqdm

    from ..agents.ddpg.trainer import Trainer

    grid = [(h, w, s) for h in horizons
            for w in (w_as if h == 0 or preview_w_as is None else preview_w_as)
            for s in seeds]
    todo = [(h, w, s, Path(train_dir) / ddpg_run_id(h, w, s)) for h, w, s in grid]
    todo = [t for t in todo if not (t[3] / "summary.json").is_file()]
    done = []
    with tqdm(total=len(todo), desc="frontier: train", unit="run", file=sys.stderr,
              disable=not progress or not todo, leave=False) as bar:
        for h, w, s, run_dir in todo:
            bar.set_postfix_str(run_dir.name)
            if run_dir.exists() and (run_dir / "config.json").is_file():
                trainer = Trainer.resume(run_dir, progress=False, tensorboard=False)
                if trainer.resume_warning:
                    bar.write(f"WARNING: {trainer.resume_warning}", file=sys.stderr)
            else:
                trainer = Trainer(train_config(h, w, s), run_dir, progress=False,
                                  tensorboard=False)
            trainer.train()
            done.append(run_dir.name)
            bar.update(1)
    return done
