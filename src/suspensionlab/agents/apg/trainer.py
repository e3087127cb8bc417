"""The APG trainer: gradient steps on fresh seeded roads, validation, checkpoints, resume.

Each iteration draws `APGConfig.roads` training roads of the authors' generator from
``default_rng([seed, ROAD_STREAM, iteration, i])`` (a function of the iteration alone, so a
resumed run sees the roads the uninterrupted one would), runs them passive and with the
actor (`adjoint.run`, `steps` control steps from rest: the paper protocol's 1000 or
shorter), and takes one Adam step on

    loss = w_v·Σ|ẋ_b|/Σ|ẋ_b|_passive + w_a·Σ|ẍ_b|/Σ|ẍ_b|_passive
           + w_sampled·Σ|ẍ_b sampled|/Σ|ẍ_b sampled|_passive

(pooled over the batch, accelerations in true time), the gradient clipped to
`grad_clip`, the learning rate decayed along a cosine from `lr` to `lr_final`. Every
`validate_every` iterations the actor is measured on the fixed validation roads
(`roads.seeds.validation_seeds`, disjoint from training and evaluation) and the paper's
humps, over `validation_steps`, with the seed's metrics as `evaluation.metrics` defines
them (`values`), and the best one is kept (`select_on`). Checkpoints (`ddpg.checkpoint`:
checksummed, atomic, the previous one kept) hold the actor, Adam's state, the best actor
and the log; a resumed run continues exactly as the uninterrupted one.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import io
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from ...common.blas import one_blas_thread
from ...common.files import atomic_write_bytes
from ...common.lock import RunLock
from ...common.numbers import percent_change, seed_statistics
from ...common.validation import InputError, require
from ...controllers.policy import MLPPolicy
from ...roads.paper import (
    MULTIHUMP_STARTS,
    PAPER_DT,
    SEED_TABLE_II,
    draw_paper_phases,
    paper_class_key,
    paper_distances,
    paper_hump_road,
    paper_iso_heights,
)
from ...roads.profile import RoadProfile
from ...roads.seeds import validation_seeds
from ...rollout.simulate import road_inputs
from ...vehicle.params import PAPER
from .. import run_folder
from ..ddpg import checkpoint as ckpt
from . import adjoint
from .closed_loop import CarMatrices
from .config import APGConfig
from .policy_net import PreviewActor

RUN = run_folder.APG
"""This trainer's run folder (`agents.run_folder`)."""
CONFIG_FILE = RUN.config_file
CHECKPOINT_FILE = run_folder.CHECKPOINT_FILE
BEST_FILE = "best_policy.safetensors"
LOG_FILE = "log.csv"
ROAD_STREAM = 7
"""Entropy word that separates the training roads' stream from any other."""
TRAINER = RUN.trainer
"""The ``trainer`` key of the checkpoints and the policy file's metadata."""
RUN_FILES = (CONFIG_FILE, CHECKPOINT_FILE, ckpt.previous_path(CHECKPOINT_FILE).name, BEST_FILE,
             LOG_FILE)
"""The files the trainer writes in a run folder (their temp files are its own to remove)."""
CELLS = ("mean_abs_v_b", "q3_abs_v_b", "mean_abs_a_b", "q3_abs_a_b",
         "sampled_mean_abs_a_b", "sampled_q3_abs_a_b")
"""The validation metrics (% change vs passive), named as `evaluation.metrics`."""


HUMP_CELLS = (("hump", "q3_abs_v_b"), ("hump", "q3_abs_a_b"), ("hump", "sampled_q3_abs_a_b"),
              ("multihump", "q3_abs_a_b"), ("multihump", "sampled_q3_abs_a_b"))
"""The hump and multi-hump cells of Table II within reach of this actuator (BENCHMARKS.md:
the others are beyond even the road-aware optimum), in the "cells" score when the humps
are trained on (`APGConfig.hump_weight` > 0)."""


def _claim(cell: str, scenario: str = "iso_E") -> float:
    """The seed's Table II value of a cell (seed-sampled cells: the same claim)."""
    return SEED_TABLE_II[scenario][cell.removeprefix("sampled_")]


def paper_roads(road_class: str, rngs: list[np.random.Generator]) -> list[RoadProfile]:
    """`roads.paper.paper_iso_road` of each generator, the heights in one product."""
    key = paper_class_key(road_class)
    heights = paper_iso_heights(key, np.stack([draw_paper_phases(r) for r in rngs]))
    return [RoadProfile(paper_distances(), h, name=f"paper:{key}") for h in heights]


def training_roads(config: APGConfig, iteration: int) -> list[RoadProfile]:
    """The roads of one iteration (a function of the seed and the iteration alone)."""
    return paper_roads(config.road_class, [np.random.default_rng(
        [config.seed, ROAD_STREAM, iteration, i]) for i in range(config.roads)])


def heights_of(roads: list, steps: int, n_ahead: int) -> torch.Tensor:
    """Road heights at the control instants, (n, steps + n_ahead + 1), as the closed loop
    reads them (`rollout.simulate.road_inputs` at the paper's 1 m/s and dt)."""
    return torch.from_numpy(road_inputs(roads, 1.0, PAPER_DT, steps, 1, preview=n_ahead))


def values(ep: adjoint.Pass) -> dict[str, float]:
    """The validation metrics' absolute values of a pass, pooled over its roads: the
    seed's mean and Q3 (`common.numbers.seed_statistics`, the definition
    `evaluation.metrics` computes them by) of ẋ_b, true-time and seed-sampled ẍ_b."""
    out = {}
    for prefix, name, x in (("", "v_b", ep.v_b), ("", "a_b", ep.a_b),
                            ("sampled_", "a_b", ep.a_b_sampled)):
        mean, q3 = seed_statistics(x)
        out[f"{prefix}mean_abs_{name}"], out[f"{prefix}q3_abs_{name}"] = mean, q3
    return out


def _rows_of(ep: adjoint.Pass, rows: slice) -> adjoint.Pass:
    """The part of a pass on some of its roads."""
    return adjoint.Pass(0.0, ep.v_b[rows], ep.a_b[rows], ep.a_b_sampled[rows])


def cells_score(change: dict[str, float], humps: bool = False) -> float:
    """The worst ratio of a reduction to the seed's over the ISO E cells (keys `CELLS`)
    and, with `humps`, the reachable hump cells (keys "hump_<cell>"): >= 1, all met."""
    ratios = [change[c] / _claim(c) for c in CELLS]
    if humps:       # a cell with a passive value of 0 (a short episode) is 0 % or NaN
        ratios += [change[f"{sc}_{c}"] / _claim(c, sc) for sc, c in HUMP_CELLS
                   if math.isfinite(change[f"{sc}_{c}"])]
    return min(ratios)


@dataclass
class TrainResult:
    """What `APGTrainer.train` returns."""

    policy: MLPPolicy
    """The best actor as a numpy policy."""
    iterations: int
    wall_s: float
    """Cumulative wall-clock over resumes [s]."""
    cpu_s: float
    """Cumulative process CPU time over resumes [s]."""
    stopped_by: str
    """"iterations" (all done), "minutes" (the time budget) or "until" (`train`'s)."""
    best_iteration: int
    best_score: float
    best_change: dict
    """The best actor's validation % changes vs passive (`CELLS`)."""
    rows: list


class APGTrainer:
    """Train a preview actor by backpropagation through the closed loop.

    Parameters
    ----------
    config : APGConfig
    run_dir : path, optional
        Where config, checkpoints, the log and the best policy go (None: nothing written).
    progress : bool
        Print one line per validation.
    """

    clock = staticmethod(time.perf_counter)

    def __init__(self, config: APGConfig, run_dir: str | Path | None = None,
                 progress: bool = True) -> None:
        self.config = config
        self.run_dir = None if run_dir is None else Path(run_dir)
        self.progress = progress
        run_folder.use_threads(config.torch_threads)
        self.car = CarMatrices.of(PAPER, PAPER_DT)
        self.n_ahead = observations_preview(config.observation)
        self.actor = PreviewActor(config.observation, config.hidden, config.scales,
                                  torch.Generator().manual_seed(config.seed), config.init_gain)
        if config.init_from is not None:
            self.actor.load_state_dict(best_actor_of(Path(config.init_from), config))
        self.optimizer = torch.optim.Adam(self.actor.parameters(), lr=config.lr)
        self.iteration = 0
        self.checkpointed: int | None = None
        """Iteration of the newest checkpoint this trainer wrote or resumed from (None: none)."""
        self.wall_s = 0.0
        self.cpu_s = 0.0
        self.best_score = -math.inf
        self.best_iteration = 0
        self.best_change: dict = {}
        self.best_actor: dict | None = None
        self.rows: list[dict] = []
        self.resume_notice: str | None = None
        """Set by `resume` when it fell back to the previous checkpoint: which and why."""
        self.resume_warning: str | None = None
        """Set by `resume` when the saved torch_threads exceed this machine's cores (the
        run uses the cores there are: `common.limits.threads_warning`)."""
        humps = [paper_hump_road(), paper_hump_road(MULTIHUMP_STARTS)]
        self.humps = heights_of(humps, config.steps, self.n_ahead)
        """The paper's hump and multi-hump roads over a training episode (trained on with
        `APGConfig.hump_weight`)."""
        roads = paper_roads("E", [np.random.default_rng(s)
                                  for s in validation_seeds(config.validation_roads)])
        self.validation_steps = config.validation_steps or config.steps
        """Control steps of a validation episode."""
        self.validation = heights_of(roads + humps, self.validation_steps, self.n_ahead)
        """The validation roads, then the hump and the multi-hump (validated always)."""
        with one_blas_thread():
            self.validation_passive = self.split(self.passive(self.validation,
                                                              self.validation_steps))
        """The passive suspension's `values` on each scenario of `validation` (`split`)."""

    # ----------------------------------------------------------------- resume
    @classmethod
    def resume(cls, run_dir: str | Path, iterations: int | None = None,
               minutes: float | None = None, progress: bool = True) -> APGTrainer:
        """A trainer that continues the run in `run_dir` from its last checkpoint;
        `iterations` and `minutes` may extend it, every other setting is the saved one's."""
        run_dir = Path(run_dir)
        config = load_config(run_dir)
        changes = {k: v for k, v in (("iterations", iterations), ("minutes", minutes))
                   if v is not None}
        config = dataclasses.replace(config, **changes)
        def restored(state: dict) -> APGTrainer:
            trainer = cls(config, run_dir, progress=progress)
            trainer.load_state(state)           # a fresh trainer per file: none half-loaded
            return trainer

        trainer, notice = run_folder.resume(run_dir, RUN, RUN_FILES, restored,
                                            sync=lambda t: t.sync_best_policy())
        if trainer is None:
            trainer = cls(config, run_dir, progress=progress)
        trainer.resume_notice = notice
        trainer.resume_warning = run_folder.threads_notice(config.torch_threads, run_dir, RUN)
        return trainer

    def state(self) -> dict:
        """Everything a checkpoint holds."""
        return {"trainer": TRAINER, "config": self.config.to_json(),
                "iteration": self.iteration, "wall_s": self.wall_s, "cpu_s": self.cpu_s,
                "actor": self.actor.state_dict(), "optimizer": self.optimizer.state_dict(),
                "best": {"score": self.best_score, "iteration": self.best_iteration,
                         "change": json.dumps(self.best_change), "actor": self.best_actor},
                "rows": json.dumps(self.rows)}

    def load_state(self, state: dict) -> None:
        """Restore from a verified checkpoint of a run with the same settings; every field
        is checked (`ddpg.checkpoint.field`): a bad one is an `InputError` naming it."""
        require(state.get("trainer") == TRAINER, "checkpoint trainer", state.get("trainer"),
                f"{TRAINER!r} (this is not an APG run's checkpoint)")
        f = ckpt.field
        saved = f(state, "config", lambda v: APGConfig.from_dict(ckpt.json_of(dict)(v)),
                  "the run's config as JSON")
        mine = dataclasses.replace(self.config, iterations=saved.iterations,
                                   minutes=saved.minutes)
        require(saved == mine, "checkpoint config", "differs from this run's config",
                "the config the checkpoint was written with (only iterations and minutes "
                "may change on resume)")
        self.iteration = f(state, "iteration", ckpt.count, "an integer >= 0")
        self.checkpointed = self.iteration
        self.wall_s = f(state, "wall_s", ckpt.number, "a number [s]")
        self.cpu_s = f(state, "cpu_s", ckpt.number, "a number [s]")
        f(state, "actor", self.actor.load_state_dict, "the state_dict of this run's actor")
        f(state, "optimizer", self.optimizer.load_state_dict, "this run's Adam state")
        self.best_score = f(state, "best.score", ckpt.number, "a number")
        self.best_iteration = f(state, "best.iteration", ckpt.count, "an integer >= 0")
        self.best_change = f(state, "best.change", ckpt.json_of(dict),
                             "the validation changes as a JSON object")
        self.best_actor = f(state, "best.actor", self._actor_state,
                            "None or the state_dict of this run's actor")
        self.rows = f(state, "rows", _rows, "the log rows as a JSON list of objects")

    def _actor_state(self, value) -> dict | None:
        """A best-actor state_dict, checked by loading it into a copy of this run's actor."""
        value = ckpt.tensors(value)
        if value is not None:
            copy.deepcopy(self.actor).load_state_dict(value)
        return value

    # ------------------------------------------------------------------ train
    def lr_at(self, iteration: int) -> float:
        """Learning rate of iteration `iteration` (0-based): cosine from lr to lr_final."""
        c = self.config
        frac = iteration / max(1, c.iterations - 1)
        return c.lr_final + 0.5 * (c.lr - c.lr_final) * (1.0 + math.cos(math.pi * min(frac, 1)))

    def layers(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The actor's (W, b) per layer after the input map, as float64 numpy arrays."""
        return [(lin.weight.detach().numpy(), lin.bias.detach().numpy())
                for lin in self.actor.linears()]

    def run(self, heights: torch.Tensor, passive: adjoint.Pass | None = None,
            grad: bool = True, groups: list[tuple[slice, float]] | None = None,
            steps: int | None = None) -> adjoint.Pass:
        """The actor's pass over `heights` (`adjoint.run`) for `steps` (default the
        training episode's); with `passive` (the passive pass on the same roads) the loss
        is the trainer's, normalised by passive's sums over each group of roads (`groups`:
        (rows, weight) pairs; default all rows, weight 1)."""
        c = self.config
        n = heights.shape[0]
        w = [np.ones(n), np.zeros(n), np.zeros(n)]
        if passive is not None:
            for rows, weight in groups or [(slice(None), 1.0)]:
                for i, (c_w, x) in enumerate(((c.w_v, passive.v_b), (c.w_a, passive.a_b),
                                              (c.w_sampled, passive.a_b_sampled))):
                    w[i][rows] = weight * c_w / np.abs(x[rows]).sum()
        return adjoint.run(self.layers(), self.actor.T.numpy(), heights.numpy(),
                           c.observation, self.car, steps or c.steps, *w, grad=grad)

    def passive(self, heights: torch.Tensor, steps: int | None = None) -> adjoint.Pass:
        """The passive suspension's pass over `heights` for `steps` (default the training
        episode's)."""
        c = self.config
        return adjoint.run(None, None, heights.numpy(), c.observation, self.car,
                           steps or c.steps, grad=False)

    def step(self) -> dict:
        """One iteration: the roads, the gradient, the Adam step. Returns its log row."""
        c = self.config
        heights = heights_of(training_roads(c, self.iteration), c.steps, self.n_ahead)
        groups = [(slice(0, c.roads), 1.0)]
        if c.hump_weight > 0:
            heights = torch.cat([heights, self.humps])
            groups += [(slice(c.roads, c.roads + 1), c.hump_weight),
                       (slice(c.roads + 1, c.roads + 2), c.hump_weight)]
        res = self.run(heights, self.passive(heights), groups=groups)
        self.optimizer.zero_grad()
        for lin, (gw, gb) in zip(self.actor.linears(), res.grads, strict=True):
            lin.weight.grad = torch.from_numpy(gw)
            lin.bias.grad = torch.from_numpy(gb)
        loss = res.loss
        norm = torch.nn.utils.clip_grad_norm_(self.actor.parameters(), c.grad_clip)
        lr = self.lr_at(self.iteration)
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        self.optimizer.step()
        self.iteration += 1
        return {"iteration": self.iteration, "loss": float(loss), "grad_norm": float(norm),
                "lr": lr}

    def split(self, ep: adjoint.Pass) -> dict[str, dict[str, float]]:
        """`values` of a pass over `validation` per scenario: {"iso_E", "hump", "multihump"}."""
        v = self.config.validation_roads
        return {sc: values(_rows_of(ep, rows)) for sc, rows in
                (("iso_E", slice(0, v)), ("hump", slice(v, v + 1)),
                 ("multihump", slice(v + 1, v + 2)))}

    def validate(self) -> dict[str, float]:
        """% change vs passive of the current actor on the validation roads (`CELLS`) and
        on the humps ("hump_<cell>", "multihump_<cell>")."""
        got = self.split(self.run(self.validation, grad=False, steps=self.validation_steps))
        out = {}
        for sc, prefix in (("iso_E", ""), ("hump", "hump_"), ("multihump", "multihump_")):
            base = self.validation_passive[sc]
            out.update({f"{prefix}{k}": percent_change(got[sc][k], base[k]) for k in CELLS})
        return out

    def score(self, change: dict[str, float]) -> float:
        """The selection score of validation changes (higher is better)."""
        c = self.config
        if c.select_on == "cells":
            return cells_score(change, humps=c.hump_weight > 0)
        return -(c.w_v * change["mean_abs_v_b"] + c.w_a * change["mean_abs_a_b"]
                 + c.w_sampled * change["sampled_mean_abs_a_b"])

    def train(self, until: int | None = None) -> TrainResult:
        """Iterate until `config.iterations` are done or the time budget is spent (or, with
        `until`, stop after that iteration, checkpointed, as an interrupted run would)."""
        if self.run_dir is None:
            return self._train(until)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        with RunLock(self.run_dir):
            if not (self.run_dir / CONFIG_FILE).exists():
                run_folder.write_config(self.run_dir, RUN, self.config.to_json() + "\n")
            return self._train(until)

    def _train(self, until: int | None = None) -> TrainResult:
        with one_blas_thread():     # the adjoint's large products: one thread (`common.blas`)
            return self._iterate(until)

    def _iterate(self, until: int | None = None) -> TrainResult:
        c = self.config
        wall0, cpu0 = self.wall_s, self.cpu_s
        t0, p0 = self.clock(), time.process_time()
        stopped_by = "iterations"
        end = c.iterations if until is None else min(until, c.iterations)
        if self.iteration == 0 and not self.rows:
            self._validate({"iteration": 0, "loss": math.nan, "grad_norm": math.nan,
                            "lr": c.lr})
        while self.iteration < end:
            row = self.step()
            self.wall_s = wall0 + self.clock() - t0
            self.cpu_s = cpu0 + time.process_time() - p0
            over = c.minutes is not None and self.wall_s >= 60.0 * c.minutes
            last = self.iteration >= c.iterations or over
            if self.iteration >= end and not last:
                self._checkpoint()
                stopped_by = "until"
                break
            if self.iteration % c.validate_every == 0 or last:
                self._validate(row)
            else:
                self.rows.append({**row, "wall_s": round(self.wall_s, 3)})
            if self.iteration % c.checkpoint_every == 0 or last:
                self._checkpoint()
            if over and self.iteration < c.iterations:
                stopped_by = "minutes"
                break
        return TrainResult(self.best_policy(), self.iteration, self.wall_s, self.cpu_s,
                           stopped_by, self.best_iteration, self.best_score,
                           dict(self.best_change), list(self.rows))

    def _validate(self, row: dict) -> None:
        change = self.validate()
        score = self.score(change)
        if score > self.best_score:
            self.best_score, self.best_iteration = score, self.iteration
            self.best_change = change
            self.best_actor = {k: v.clone() for k, v in self.actor.state_dict().items()}
            if self.run_dir is not None:
                self.best_policy().save(self.run_dir / BEST_FILE, self.metadata())
        self.rows.append({**row, "wall_s": round(self.wall_s, 3), "score": score,
                          **{f"val_{k}": v for k, v in change.items()}})
        if self.progress:
            cells = " ".join(f"{k} {v:+.2f}" for k, v in change.items()
                             if k in CELLS or k.startswith("hump_q3"))
            print(f"iteration {self.iteration}/{self.config.iterations}: validation {cells} "
                  f"(% vs passive), score {score:.4f}; best {self.best_iteration} "
                  f"({self.wall_s:.0f} s)", flush=True)

    def _checkpoint(self) -> None:
        if self.run_dir is None:
            return
        run_folder.save_checkpoint(self.run_dir, RUN, self.state())
        self.checkpointed = self.iteration
        names = sorted({k for r in self.rows for k in r}, key=lambda k: (k != "iteration", k))
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=names)
        writer.writeheader()
        writer.writerows(self.rows)
        atomic_write_bytes(self.run_dir / LOG_FILE, buf.getvalue().encode())

    def policy(self, name: str = "apg") -> MLPPolicy:
        """The current actor as a numpy policy."""
        return self.actor.to_policy(name)

    def sync_best_policy(self) -> None:
        """Write the run folder's best policy file from the best actor of this state (on
        resume: a kill after a validation's write but before its checkpoint left a newer
        file than the state restored)."""
        if self.run_dir is not None and self.best_actor is not None:
            self.best_policy().save(self.run_dir / BEST_FILE, self.metadata())

    def best_policy(self, name: str = "apg") -> MLPPolicy:
        """The best validated actor (the current one before any validation)."""
        if self.best_actor is None:
            return self.policy(name)
        current = {k: v.clone() for k, v in self.actor.state_dict().items()}
        self.actor.load_state_dict(self.best_actor)
        try:
            return self.policy(name)
        finally:
            self.actor.load_state_dict(current)

    def metadata(self) -> dict[str, str]:
        """The policy file's metadata: which trainer, config and iteration made it."""
        c = self.config
        return {"trainer": TRAINER, "preset": c.preset, "seed": str(c.seed),
                "iteration": str(self.best_iteration), "config": c.to_json()}


def best_actor_of(run_dir: Path, config: APGConfig) -> dict:
    """The best actor's state_dict of an APG run folder, for `APGConfig.init_from`;
    `InputError` unless it is one with the same observation and widths."""
    where = f"init_from = {str(run_dir)!r}"
    require(run_dir.is_dir(), "init_from", str(run_dir), "an existing APG run folder")
    found = run_folder.load_newest(run_dir, RUN)
    if found is None:
        raise InputError(f"{where}: no {CHECKPOINT_FILE} there")
    state, used = found[0], found[1]
    require(state.get("trainer") == TRAINER, "init_from", str(run_dir), "an APG run folder")
    try:
        saved = ckpt.field(state, "config", lambda v: APGConfig.from_dict(ckpt.json_of(dict)(v)),
                           "the run's config as JSON")
        best = ckpt.field(state, "best.actor", ckpt.tensors, "None or an actor's state_dict")
        actor = ckpt.field(state, "actor", ckpt.tensors, "an actor's state_dict")
    except InputError as exc:
        raise InputError(f"{where}: {used}: {exc}") from None
    same = (saved.observation, saved.hidden, saved.scales) == (
        config.observation, config.hidden, config.scales)
    if not same:
        raise InputError(f"{where}: its actor reads {saved.observation} with widths "
                         f"{list(saved.hidden)} and scales {list(saved.scales)}; this run's "
                         f"{config.observation}, {list(config.hidden)}, {list(config.scales)}")
    return best if best is not None else actor


def observations_preview(observation: str) -> int:
    """Samples ahead an observation set reads."""
    from ...rollout import observations

    return observations.preview_length(observation)


def load_config(run_dir: Path) -> APGConfig:
    """The config of an APG run folder; `FileNotFoundError` if it is not one."""
    return run_folder.read_config(run_dir, RUN, APGConfig.from_dict)


def _rows(value) -> list[dict]:
    rows = ckpt.json_of(list)(value)
    if not all(isinstance(r, dict) for r in rows):
        raise TypeError("a row is not a JSON object")
    return rows
