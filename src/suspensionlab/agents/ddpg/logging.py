"""What a run writes besides checkpoints: the per-episode CSV, TensorBoard scalars, Fig. 3,
and what it shows while it runs (`TrainBar`).

The CSV is rewritten whole and atomically after every episode (a few hundred
short rows), so it is always complete up to some episode; on resume it is
cut back to the checkpoint's episode. TensorBoard events after the
checkpoint are purged on resume (``SummaryWriter(purge_step=...)``).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from ...common.files import atomic_write_bytes

COLUMNS = ("episode", "env_steps", "grad_steps", "sigma", "return_mean", "return_min",
           "return_max", "critic_loss", "actor_loss", "val_velocity", "val_acceleration",
           "val_score", "best_score", "best_episode", "wall_s")
"""Columns of log.csv: returns are per env episode (sum of rewards), val_* are the
validation % changes against passive (empty when not validated), wall_s is the run's
cumulative wall-clock [s]."""

TB_SCALARS = {"return_mean": "train/return", "critic_loss": "train/critic_loss",
              "actor_loss": "train/actor_loss", "sigma": "train/sigma",
              "val_velocity": "validation/velocity_pct", "val_acceleration":
              "validation/acceleration_pct", "val_score": "validation/score"}
"""log.csv column → TensorBoard tag."""


def _fmt(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, float):
        return f"{value:.8g}"
    return str(value)


def write_csv(path: str | Path, rows: Sequence[dict]) -> None:
    """All rows (dicts keyed by `COLUMNS`) as one CSV, atomically."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow([_fmt(row.get(c)) for c in COLUMNS])
    atomic_write_bytes(path, buf.getvalue().encode())


def read_csv(path: str | Path) -> list[dict]:
    """Rows of a log.csv as dicts of floats (None for empty cells; episode as int)."""
    with open(path, newline="") as fh:
        rows = []
        for raw in csv.DictReader(fh):
            row = {k: (float(v) if v != "" else None) for k, v in raw.items()}
            row["episode"] = int(row["episode"])
            rows.append(row)
    return rows


class TensorBoardLog:
    """Scalars per episode under `log_dir`; `purge_step` drops events from a killed run."""

    def __init__(self, log_dir: str | Path, purge_step: int | None = None) -> None:
        from torch.utils.tensorboard import SummaryWriter

        self.writer = SummaryWriter(log_dir=str(log_dir), purge_step=purge_step, flush_secs=10)

    def log(self, row: dict) -> None:
        step = int(row["episode"])
        for column, tag in TB_SCALARS.items():
            value = row.get(column)
            if value is not None and math.isfinite(value):
                self.writer.add_scalar(tag, value, step)

    def close(self) -> None:
        self.writer.flush()
        self.writer.close()


class TrainBar:
    """The trainer's progress bar on stderr, its total what stops the run.

    With episodes alone the bar counts episodes (or another trainer's steps, `unit`: the car
    APG trainer's iterations), with tqdm's rate and time left. With a time budget
    (``minutes``) it counts seconds of the run's clock (over resumes), so that it ends where
    the run ends: its total is the budget, or sooner the time the episodes left take at this
    session's mean episode time, if that is less; the episode count is in its postfix.
    """

    def __init__(self, episodes: int, episode: int, minutes: float | None, wall_s: float,
                 desc: str, enabled: bool = True, unit: str = "ep") -> None:
        from tqdm import tqdm

        self.episodes, self.first, self.wall0 = episodes, episode, wall_s
        self.budget = None if minutes is None else 60.0 * minutes
        if self.budget is None:
            self.bar = tqdm(total=episodes, initial=episode, unit=unit, disable=not enabled,
                            dynamic_ncols=True, desc=desc)
        else:
            self.bar = tqdm(total=self.budget, initial=min(wall_s, self.budget), unit="s",
                            disable=not enabled, dynamic_ncols=True, desc=desc,
                            bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} s "
                                       "[{elapsed}<{remaining}{postfix}]")

    def total_s(self, episode: int, wall_s: float) -> float:
        """The seconds the run will have taken when it stops: the budget, or the episodes
        left at this session's mean episode time if they end sooner."""
        done = episode - self.first
        if done <= 0:
            return self.budget
        per_episode = (wall_s - self.wall0) / done
        return min(self.budget, wall_s + (self.episodes - episode) * per_episode)

    def update(self, episode: int, wall_s: float, postfix: str) -> None:
        """After an episode: the count, or the run's time and the projected total."""
        if self.budget is None:
            self.bar.set_postfix_str(postfix, refresh=False)
            self.bar.update(1)
            return
        self.bar.total = max(self.total_s(episode, wall_s), wall_s)
        self.bar.set_postfix_str(f"episode {episode}/{self.episodes}, {postfix}",
                                 refresh=False)
        self.bar.update(wall_s - self.bar.n)

    def close(self) -> None:
        self.bar.close()
