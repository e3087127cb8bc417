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
from the car's LQR).

The actor reads the observation scaled per column by 1/RMS of that column on the passive
run of iteration 0's roads (fixed thereafter, a function of the seed), then a ReLU MLP with
tanh out; `policy` exports it as an `MLPPolicy` (scale folded in as ``obs_scale``) that
`evaluate --vehicle half|full` reads. Budgets are iterations; the same config gives the
same policy on any machine load.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from ...common.limits import require_seed, require_threads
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
from . import comfort

CAR_ROAD_STREAM = 11
"""Entropy word that separates the car trainer's road stream from any other."""
IMITATION_BATCH = 4096
"""Samples per Adam step of the behaviour-cloning fit (`CarAPGTrainer.imitate`)."""
IMITATION_TARGET = 0.995
"""Cloning targets are clipped to ±this: the actor's tanh reaches ±1 only at infinity."""


@dataclass(frozen=True)
class CarAPGConfig:
    """Everything that defines a car APG run."""

    vehicle: str = "half"
    """"half" or "full" (the seed's actuator per corner)."""
    observation: str = "state"
    """The actor's observation set (`rollout.observations`)."""
    hidden: tuple[int, ...] = (32, 32)
    """Hidden widths of the ReLU MLP [-]."""
    roads: int = 12
    """Training roads per iteration [-]."""
    steps: int = 400
    """Control steps per training episode (dt = 0.01 s) [-]."""
    substeps: int = 2
    """Road samples per control step in training (the protocol evaluates at 10) [-]."""
    iterations: int = 80
    """Gradient steps [-]."""
    lr: float = 1e-2
    """Adam's learning rate [-]."""
    grad_clip: float = 1.0
    """Largest gradient norm [-]."""
    init_gain: float = 0.3
    """The output layer's initial weights scaled by this (start near passive) [-]."""
    hump_fraction: float = 0.2
    """Probability that a training road is the 5 m/s hump or multi-hump [-]."""
    weights: comfort.Weights = comfort.Weights()
    """The objective's weights (`comfort.Weights`)."""
    init_law: str | None = None
    """A classic law (`controllers.registry.make_controller`'s name, e.g. "lqr") the actor
    is first fitted to by behaviour cloning in its own closed loop (`CarAPGTrainer.imitate`),
    so the gradient steps start from it; None starts near passive. The law must read the
    actor's observation set."""
    init_iterations: int = 4
    """The law drives the roads of iterations 0 … init_iterations − 1 for the cloning data
    [-]."""
    init_epochs: int = 1500
    """Adam steps of the cloning fit, batches of `IMITATION_BATCH` samples [-]."""
    seed: int = 0
    """Seed of the initial weights and the training roads [-]."""
    torch_threads: int = 1
    """torch intra-op threads [-]."""

    def __post_init__(self) -> None:
        require(self.vehicle in ("half", "full"), "vehicle", self.vehicle, "half or full")
        for name in ("roads", "steps", "substeps", "iterations", "torch_threads",
                     "init_iterations", "init_epochs"):
            require(isinstance(getattr(self, name), int) and getattr(self, name) >= 1, name,
                    getattr(self, name), "an integer >= 1")
        require(0.0 <= self.hump_fraction <= 1.0, "hump_fraction", self.hump_fraction,
                "a number in [0, 1]")
        require(self.lr > 0 and self.grad_clip > 0 and self.init_gain > 0, "lr, grad_clip, "
                "init_gain", (self.lr, self.grad_clip, self.init_gain), "numbers > 0")
        require_seed(self.seed, "seed")
        require_threads(self.torch_threads, "torch_threads")
        observations.parse(self.observation)
        if self.init_law is not None:
            from ...controllers.names import CAR_NAMES, CLASSIC_NAMES

            laws = [n for n in (*CLASSIC_NAMES, *CAR_NAMES) if n != "passive"]
            require(self.init_law in laws, "init_law", self.init_law,
                    f"one of {', '.join(laws)} (or None: start near passive)")
        require(len(self.hidden) >= 1 and all(isinstance(h, int) and h >= 1
                                              for h in self.hidden),
                "hidden", self.hidden, "one or more integer widths >= 1")


def training_roads(config: CarAPGConfig, iteration: int) -> tuple[list, list[float]]:
    """The roads and speeds [m/s] of one iteration (a function of the seed and iteration)."""
    roads, speeds = [], []
    length = max(STANDARD_SPEEDS) * config.steps * PAPER_DT + 20.0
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


class CarAPGTrainer:
    """Train a car actor by backpropagation through the differentiable closed loop."""

    def __init__(self, config: CarAPGConfig) -> None:
        self.config = c = config
        torch.set_num_threads(c.torch_threads)
        self.model = make_vehicle(c.vehicle)
        self.twin = DifferentiableRollout(self.model, PAPER_DT, c.steps, c.substeps,
                                          c.observation)
        d = observations.dimension(c.observation, self.model.n_states, self.model.n_corners)
        self.actor = CarActor(d, self.model.n_actuators, c.hidden,
                              torch.Generator().manual_seed(c.seed), c.init_gain)
        self.optimizer = torch.optim.Adam(self.actor.parameters(), lr=c.lr)
        self.iteration = 0
        self.cpu_s = 0.0
        self.rows: list[dict] = []
        self._passive = lambda obs: torch.zeros(obs.shape[0], self.model.n_actuators,
                                                dtype=torch.float64)
        self.law = None
        if c.init_law is not None:                  # refused before any work if unfit
            from ...controllers.registry import make_controller

            self.law = make_controller(c.init_law, vehicle=self.model)
            require(getattr(self.law, "observation", None) == c.observation, "init_law",
                    c.init_law, f"a law that reads the actor's observation {c.observation!r} "
                    f"(it reads {getattr(self.law, 'observation', None)!r})")

    def heights(self, roads, speeds) -> np.ndarray:
        return sample_roads(roads, speeds, self.model, PAPER_DT / self.config.substeps,
                            self.twin.n_road)

    def objective_values(self, actor, roads, speeds, heights=None):
        """(`comfort.values` (n, 5), the trajectory) of `actor` on the roads."""
        h = self.heights(roads, speeds) if heights is None else heights
        tr = self.twin.run(actor, h, roads, speeds)
        return comfort.values(tr, PAPER_DT, self.model.static_tyre_load), tr

    def step(self) -> dict:
        """One iteration: roads, passive, the actor's pass, the gradient, the Adam step."""
        c = self.config
        p0 = time.process_time()
        roads, speeds = training_roads(c, self.iteration)
        h = self.heights(roads, speeds)
        with torch.no_grad():
            passive, tr = self.objective_values(self._passive, roads, speeds, h)
            if self.iteration == 0:
                rms = tr.obs.reshape(-1, tr.obs.shape[-1]).pow(2).mean(0).sqrt()
                self.actor.scale.copy_(torch.where(rms > 0, 1.0 / rms, torch.ones_like(rms)))
        imitation = self.imitate() if self.iteration == 0 and self.law is not None else None
        got, _ = self.objective_values(self.actor, roads, speeds, h)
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
        roads of the first `init_iterations` iterations; the actor is then fitted to its
        actions (clipped to ±`IMITATION_TARGET`) on the observations it met, `init_epochs`
        Adam steps of `IMITATION_BATCH` samples drawn by a generator of the seed, at the
        trainer's learning rate. A function of the config, as the gradient steps are.
        """
        c = self.config
        obs, act = [], []

        def law(o: torch.Tensor) -> torch.Tensor:
            a = torch.as_tensor(self.law.act(o.detach().numpy()), dtype=torch.float64)
            obs.append(o.detach())
            act.append(a)
            return a

        with torch.no_grad():
            for i in range(c.init_iterations):
                roads, speeds = training_roads(c, i)
                self.law.reset(len(roads))
                self.twin.run(law, self.heights(roads, speeds), roads, speeds)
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
