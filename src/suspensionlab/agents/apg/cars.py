"""APG on the half and full car: Adam steps on the comfort objective through the
differentiable closed loop (`rollout.differentiable`), on a road mix like the standard
protocol's.

Each iteration draws `CarAPGConfig.roads` training roads, road i of iteration k from
``default_rng([seed, CAR_ROAD_STREAM, k, i])`` (entropy lists, so never the stream of an
evaluation or validation road, whose seeds are single integers, `roads.seeds`): with
probability `hump_fraction` the standard protocol's hump or multi-hump at 5 m/s, else an
ISO 8608 road of a class drawn from A–E at a speed drawn from {10, 20, 30} m/s, two tracks
1.4 m apart (`iso8608_two_track`, the protocol's generator; a half car reads the left one).
It runs the batch passive and with the actor, and takes one Adam step on `comfort.loss`
(each term over passive on the same road), the gradient norm clipped to `grad_clip`. With
`init_law` the actor is first fitted to a classic law by behaviour cloning (`imitate`), so
the gradient steps start from that law instead of near passive (`pretrained-full` starts
from the car's LQR). With domain randomisation (`CarAPGConfig.randomised`: groups, actuator
lag and delay, sensor noise, parameter spread) each group of the batch runs, passive and
with the actor, through its own closed loop of its draw (`car_randomise`), and the loss is
taken over the whole batch as without.

The actor reads the observation scaled per column by 1/RMS of that column on the passive
run of iteration 0's roads (fixed thereafter, a function of the seed), then a ReLU MLP with
tanh out; `policy` exports it as an `MLPPolicy` (scale folded in as ``obs_scale``) that
`evaluate --vehicle half|full` reads. A ``state-preview:N`` actor reads N road samples
ahead of each corner: by default the ideal preview, one control step apart off the road
grid the twin integrates, else `CarAPGConfig.preview`'s sensor (its noise from
`PREVIEW_STREAM`); a ``state`` law to clone is given the state columns of it. Budgets are
iterations; the same config gives the same policy on any machine load.
"""

from __future__ import annotations

import json
import time

import numpy as np
import torch
from torch import nn

from ...common.limits import thread_count
from ...common.validation import require
from ...controllers.policy import MLPPolicy
from ...roads.paper import MULTIHUMP_STARTS, PAPER_DT
from ...roads.presets import TWO_TRACK_WIDTH
from ...roads.standard import STANDARD_CLASSES, STANDARD_HUMP_SPEED, STANDARD_SPEEDS, hump_at
from ...roads.two_track import iso8608_two_track
from ...rollout import observations
from ...rollout.differentiable import DifferentiableRollout
from ...rollout.engine import sample_roads
from ...vehicle.registry import make_vehicle
from ..ddpg import checkpoint as ckpt
from . import comfort
from .car_config import CarAPGConfig
from .car_randomise import draw_groups

CAR_ROAD_STREAM = 11
"""Entropy word that separates the car trainer's road stream from any other."""
IMITATION_BATCH = 4096
"""Samples per Adam step of the behaviour-cloning fit (`CarAPGTrainer.imitate`)."""
IMITATION_TARGET = 0.995
"""Cloning targets are clipped to ±this: the actor's tanh reaches ±1 only at infinity."""
PREVIEW_STREAM = 13
"""Entropy word of the preview sensor's noise (`CarAPGConfig.preview`): road i of iteration k
reads ``default_rng([seed, PREVIEW_STREAM, k, i])``."""
TRAINER = "suspensionlab.agents.apg.cars"
"""The ``trainer`` key of the checkpoints and the policy file's metadata."""

__all__ = ["CarAPGConfig", "CarAPGTrainer", "CarActor", "training_roads"]


def training_roads(config: CarAPGConfig, iteration: int) -> tuple[list, list[float]]:
    """The roads and speeds [m/s] of one iteration (a function of the seed and iteration);
    long enough for the episode and the preview's samples ahead at the highest speed."""
    roads, speeds = [], []
    length = max(STANDARD_SPEEDS) * config.steps * PAPER_DT + 20.0 + ahead_m(config)
    for i in range(config.roads):
        rng = np.random.default_rng([config.seed, CAR_ROAD_STREAM, iteration, i])
        if rng.random() < config.hump_fraction:
            starts = MULTIHUMP_STARTS if rng.random() < 0.5 else (1.0,)
            roads.append(hump_at(starts, STANDARD_HUMP_SPEED, "hump"))
            speeds.append(STANDARD_HUMP_SPEED)
            continue
        cls = STANDARD_CLASSES[rng.integers(len(STANDARD_CLASSES))]
        v = STANDARD_SPEEDS[rng.integers(len(STANDARD_SPEEDS))]
        roads.append(iso8608_two_track(cls, length, rng, track=TWO_TRACK_WIDTH, dx=0.01))
        speeds.append(v)
    return roads, speeds


def ahead_m(config: CarAPGConfig) -> float:
    """The farthest the actor's preview reads ahead at the highest training speed [m]."""
    n = observations.preview_length(config.observation)
    p = config.preview
    if p is not None and p.basis == "distance":
        return n * p.spacing
    return max(STANDARD_SPEEDS) * n * (PAPER_DT if p is None or p.spacing is None
                                       else p.spacing)


def preview_rngs(config: CarAPGConfig, iteration: int, rows: slice
                 ) -> list[np.random.Generator] | None:
    """The preview noise generators of roads `rows` of an iteration (None: ideal preview)."""
    if config.preview is None:
        return None
    return [np.random.default_rng([config.seed, PREVIEW_STREAM, iteration, i])
            for i in range(rows.start, rows.stop)]


class CarActor(nn.Module):
    """obs (n, d) → action (n, n_actuators) in (−1, 1): tanh(MLP(scale·obs)), float64."""

    def __init__(self, d: int, n_act: int, hidden, generator: torch.Generator,
                 init_gain: float) -> None:
        super().__init__()
        self.register_buffer("scale", torch.ones(d, dtype=torch.float64))
        sizes = [d, *hidden, n_act]
        layers: list[nn.Module] = []
        for i in range(len(sizes) - 1):
            lin = nn.Linear(sizes[i], sizes[i + 1], dtype=torch.float64)
            bound = 1.0 / np.sqrt(sizes[i])
            with torch.no_grad():
                lin.weight.uniform_(-bound, bound, generator=generator)
                lin.bias.uniform_(-bound, bound, generator=generator)
            layers += [lin, nn.ReLU() if i < len(sizes) - 2 else nn.Tanh()]
        self.net = nn.Sequential(*layers)
        with torch.no_grad():
            self.net[-2].weight.mul_(init_gain)
            self.net[-2].bias.zero_()

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs * self.scale)


def law_columns(name: str, law_observation: str | None, observation: str,
                model) -> slice | None:
    """The columns of the actor's observation `observation` the law `name` (which reads
    `law_observation`) is given: None (all) for the same set, the leading ``state`` columns
    of a ``state-preview:N`` set for a ``state`` law; `InputError` for any other law."""
    if law_observation == observation:
        return None
    S, C = model.n_states, model.n_corners
    state = observations.layout("state", S, C)
    ours = observations.layout(observation, S, C)
    fits = law_observation == "state" and all(ours.get(k) == v for k, v in state.items())
    require(fits, "init_law", name, f"a law that reads the actor's observation "
            f"{observation!r}, or 'state' when the actor reads state-preview:N (it reads "
            f"{law_observation!r})")
    return slice(0, max(b.stop for b in state.values()))


class CarAPGTrainer:
    """Train a car actor by backpropagation through the differentiable closed loop."""

    def __init__(self, config: CarAPGConfig) -> None:
        self.config = c = config
        torch.set_num_threads(thread_count(c.torch_threads))
        self.model = make_vehicle(c.vehicle)
        self.twin = DifferentiableRollout(self.model, PAPER_DT, c.steps, c.substeps,
                                          c.observation, preview=c.preview)
        d = observations.dimension(c.observation, self.model.n_states, self.model.n_corners)
        self.actor = CarActor(d, self.model.n_actuators, c.hidden,
                              torch.Generator().manual_seed(c.seed), c.init_gain)
        self.optimizer = torch.optim.Adam(self.actor.parameters(), lr=c.lr)
        self.iteration = 0
        self.cpu_s = 0.0
        self.rows: list[dict] = []
        self.obs_rms: np.ndarray | None = None
        """Each observation column's RMS on the passive run of iteration 0's roads (the
        actor's input scale is its inverse; the sensor noise's unit)."""
        self._passive = lambda obs: torch.zeros(obs.shape[0], self.model.n_actuators,
                                                dtype=torch.float64)
        self.law = None
        self.law_columns: slice | None = None
        if c.init_law is not None:                  # refused before any work if unfit
            from ...controllers.registry import make_controller

            self.law = make_controller(c.init_law, vehicle=self.model)
            self.law_columns = law_columns(c.init_law, getattr(self.law, "observation", None),
                                           c.observation, self.model)

    def heights(self, roads, speeds) -> np.ndarray:
        return sample_roads(roads, speeds, self.model, PAPER_DT / self.config.substeps,
                            self.twin.n_road)

    def objective_values(self, actor, roads, speeds, heights=None, iteration=None):
        """(`comfort.values` (n, 5), the trajectory) of `actor` on the roads (the preview
        noise of `iteration`'s, default the current one's)."""
        h = self.heights(roads, speeds) if heights is None else heights
        k = self.iteration if iteration is None else iteration
        tr = self.twin.run(actor, h, roads, speeds,
                           preview_rngs(self.config, k, slice(0, len(roads))))
        return comfort.values(tr, PAPER_DT, self.model.static_tyre_load), tr

    def _set_scale(self, tr) -> None:
        """The actor's input scale 1/RMS of each column of a passive run's observations."""
        rms = tr.obs.reshape(-1, tr.obs.shape[-1]).pow(2).mean(0).sqrt()
        self.actor.scale.copy_(torch.where(rms > 0, 1.0 / rms, torch.ones_like(rms)))
        self.obs_rms = rms.numpy().copy()

    def group_values(self, actor, groups, roads, speeds, heights) -> torch.Tensor:
        """`comfort.values` (n, 5) of `actor` with each group of roads driven through its
        own draw (`car_randomise`: (draw, twin, model) triples), in road order."""
        out = []
        for draw, twin, model in groups:
            r = draw.rows
            tr = twin.run(actor, heights[r], roads[r], speeds[r],
                          preview_rngs(self.config, self.iteration, r),
                          sensor_rngs=draw.rngs())
            out.append(comfort.values(tr, PAPER_DT, model.static_tyre_load))
        return torch.cat(out)

    def step(self) -> dict:
        """One iteration: roads, passive, the actor's pass, the gradient, the Adam step."""
        c = self.config
        p0 = time.process_time()
        roads, speeds = training_roads(c, self.iteration)
        h = self.heights(roads, speeds)
        with torch.no_grad():
            if not c.randomised:
                passive, tr = self.objective_values(self._passive, roads, speeds, h)
                if self.iteration == 0:
                    self._set_scale(tr)
            else:
                if self.iteration == 0:
                    self._set_scale(self.objective_values(self._passive, roads, speeds, h)[1])
                groups = [(d, *d.twin(c, self.obs_rms))
                          for d in draw_groups(c, self.iteration, self.model.params)]
                passive = self.group_values(self._passive, groups, roads, speeds, h)
        imitation = self.imitate() if self.iteration == 0 and self.law is not None else None
        if not c.randomised:
            got, _ = self.objective_values(self.actor, roads, speeds, h)
        else:
            got = self.group_values(self.actor, groups, roads, speeds, h)
        loss = comfort.loss(got, passive, c.weights)
        self.optimizer.zero_grad()
        loss.backward()
        norm = torch.nn.utils.clip_grad_norm_(self.actor.parameters(), c.grad_clip)
        self.optimizer.step()
        self.iteration += 1
        self.cpu_s += time.process_time() - p0
        ratio = comfort.ratios(got, passive).mean(0).detach().numpy()   # as the loss sees
        row = {"iteration": self.iteration, "loss": float(loss.detach()),
               "grad_norm": float(norm),
               "cpu_s": round(self.cpu_s, 3),
               **{f"{t}_ratio": float(r) for t, r in zip(comfort.TERMS, ratio, strict=True)},
               **({} if imitation is None else {"imitation_mse": imitation})}
        self.rows.append(row)
        return row

    def imitate(self) -> float:
        """Fit the actor to `init_law` by behaviour cloning; the final batch's mean squared
        error in action units.

        The law drives the twin (the closed loop `Rollout` runs: tests pin them) over the
        roads of the first `init_iterations` iterations, on the nominal car (no
        randomisation), reading its columns of the actor's observation (`law_columns`); the
        actor is then fitted to its actions (clipped to ±`IMITATION_TARGET`) on the
        observations it met, `init_epochs` Adam steps of `IMITATION_BATCH` samples drawn by
        a generator of the seed, at the trainer's learning rate. A function of the config,
        as the gradient steps are.
        """
        c = self.config
        obs, act = [], []
        cols = self.law_columns

        def law(o: torch.Tensor) -> torch.Tensor:
            x = o.detach()
            a = torch.as_tensor(self.law.act((x if cols is None else x[:, cols]).numpy()),
                                dtype=torch.float64)
            obs.append(x)
            act.append(a)
            return a

        with torch.no_grad():
            for i in range(c.init_iterations):
                roads, speeds = training_roads(c, i)
                self.law.reset(len(roads))
                self.twin.run(law, self.heights(roads, speeds), roads, speeds,
                              preview_rngs(c, i, slice(0, len(roads))))
        X = torch.cat(obs)
        Y = torch.cat(act).clamp(-IMITATION_TARGET, IMITATION_TARGET)
        fit = torch.optim.Adam(self.actor.parameters(), lr=c.lr)
        draw = torch.Generator().manual_seed(c.seed)
        with torch.enable_grad():
            for _ in range(c.init_epochs):
                idx = torch.randint(0, X.shape[0], (min(IMITATION_BATCH, X.shape[0]),),
                                    generator=draw)
                mse = ((self.actor(X[idx]) - Y[idx]) ** 2).mean()
                fit.zero_grad()
                mse.backward()
                fit.step()
        return float(mse.detach())

    def train(self, progress: bool = True) -> list[dict]:
        """All `iterations` (the budget: no wall-clock limit)."""
        while self.iteration < self.config.iterations:
            row = self.step()
            if progress:
                print(" ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                               for k, v in row.items()), flush=True)
        return self.rows

    def policy(self, name: str = "apg-car") -> MLPPolicy:
        """The actor as an `MLPPolicy` on the raw observation (the scale as obs_scale)."""
        lin = [m for m in self.actor.net if isinstance(m, nn.Linear)]
        return MLPPolicy([m.weight.detach().numpy().copy() for m in lin],
                         [m.bias.detach().numpy().copy() for m in lin],
                         observation=self.config.observation,
                         obs_scale=self.actor.scale.numpy().copy(), name=name,
                         vehicle=self.config.vehicle)

    # ------------------------------------------------------------- checkpoints
    def state(self) -> dict:
        """Everything a checkpoint holds: with the config and the iteration, the actor (its
        input scale too), Adam's state, the passive RMS, the CPU time and the log rows."""
        return {"trainer": TRAINER, "config": self.config.to_json(),
                "iteration": self.iteration, "cpu_s": self.cpu_s,
                "actor": self.actor.state_dict(), "optimizer": self.optimizer.state_dict(),
                "obs_rms": None if self.obs_rms is None else torch.from_numpy(self.obs_rms),
                "rows": json.dumps(self.rows)}

    def load_state(self, state: dict) -> None:
        """Restore from a verified checkpoint of a run with the same config (only
        `iterations` may differ); every field is checked (`ddpg.checkpoint.field`): a bad
        one is an `InputError` naming it."""
        require(state.get("trainer") == TRAINER, "checkpoint trainer", state.get("trainer"),
                f"{TRAINER!r} (this is not a car APG run's checkpoint)")
        f = ckpt.field
        saved = f(state, "config", lambda v: CarAPGConfig.from_dict(ckpt.json_of(dict)(v)),
                  "the run's config as JSON")
        mine = CarAPGConfig.from_dict({**json.loads(self.config.to_json()),
                                       "iterations": saved.iterations})
        require(saved == mine, "checkpoint config", "differs from this run's config",
                "the config the checkpoint was written with (only iterations may change on "
                "resume)")
        self.iteration = f(state, "iteration", ckpt.count, "an integer >= 0")
        self.cpu_s = f(state, "cpu_s", ckpt.number, "a number [s]")
        f(state, "actor", self.actor.load_state_dict, "the state_dict of this run's actor")
        f(state, "optimizer", self.optimizer.load_state_dict, "this run's Adam state")
        self.obs_rms = f(state, "obs_rms", self._rms, "None or one RMS per observation column")
        self.rows = f(state, "rows", _rows, "the log rows as a JSON list of objects")

    def _rms(self, value) -> np.ndarray | None:
        if value is None:
            return None
        d = self.actor.scale.shape[0]
        if not (isinstance(value, torch.Tensor) and tuple(value.shape) == (d,)
                and value.dtype == torch.float64 and bool(torch.isfinite(value).all())):
            raise TypeError(f"not {d} finite float64 values")
        return value.numpy().copy()


def _rows(value) -> list[dict]:
    rows = ckpt.json_of(list)(value)
    if not all(isinstance(r, dict) for r in rows):
        raise TypeError("a row is not a JSON object")
    return rows
