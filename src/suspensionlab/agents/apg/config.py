"""The APG trainer's configuration: one frozen, validated dataclass and its named presets.

An *iteration* is one gradient step: one batched episode of `roads` fresh seeded paper
roads, backpropagated through (`adjoint`).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, fields

from ...common.limits import require_memory, require_seed
from ...common.validation import InputError, require
from ...roads.paper import PAPER_CLASSES, PAPER_STEPS
from ...roads.seeds import MAX_VALIDATION_ROADS
from ...rollout import observations
from ..ddpg.presets import _integer, _is_seq, _real, config_from_dict

SELECTIONS = ("objective", "cells")
"""How the best actor is kept: the validation objective, or the seed's ISO E cells."""
KINDS = ("state", "state-preview")
"""Observation kinds the actor can read (`rollout.observations`): the adjoint's
(`adjoint.STATE_KINDS`)."""

_INT = ("steps", "roads", "iterations", "seed", "validate_every", "validation_roads",
        "checkpoint_every", "torch_threads")
_FLOAT = ("w_v", "w_a", "w_sampled", "hump_weight", "lr", "lr_final", "grad_clip",
          "init_gain")


@dataclass(frozen=True)
class APGConfig:
    """Everything that defines an APG run (analytic policy gradient through the car)."""

    preset: str = "apg-preview"
    """Name of the preset this config started from (informational)."""
    observation: str = "state-preview:100"
    """The actor's observation (`rollout.observations`): ``state-preview:N`` is the
    car's state, x_r, ẋ_r and N road samples ahead, one control step apart (N = 100:
    1 s, 1 m at the paper's 1 m/s)."""
    hidden: tuple[int, ...] = (64, 64)
    """Hidden widths of the ReLU MLP (tanh out, 2 actions) [-]."""
    scales: tuple[float, ...] = (60.0, 300.0, 10.0, 4.0, 3.0, 40.0)
    """Fixed input map's scales: deflection x_b − x_w [1/m], tyre deflection x_w − x_r
    [1/m], ẋ_b, ẋ_w, ẋ_r [s/m] (the ``paper`` kinds: also their previous values), preview
    p_j [1/m]: about 1/RMS of each on passive class-E paper roads (`policy_net`)."""
    w_v: float = 1.0
    """Weight of mean|ẋ_b| / passive's in the loss [-]."""
    w_a: float = 1.0
    """Weight of the true-time mean|ẍ_b| / passive's [-]."""
    w_sampled: float = 0.0
    """Weight of the seed-sampled mean|ẍ_b| / passive's [-]."""
    hump_weight: float = 0.0
    """Weight of the paper's hump and multi-hump roads (each one, added to every
    iteration's roads) against the class-E batch in the loss: each group's term is
    w_v·Σ|ẋ_b|/P_v + w_a·Σ|ẍ_b|/P_a + w_sampled·… over its own passive sums [-]."""
    init_from: str | None = None
    """Start from the best actor of this APG run folder (its checkpoint; the same
    observation and widths) instead of random weights; None = random."""
    road_class: str = "E"
    """Class of the training roads (the authors' generator, `roads.paper.paper_iso_road`)."""
    steps: int = PAPER_STEPS
    """Control steps per episode (0.01 s each; the paper protocol's 1000) [-]."""
    roads: int = 32
    """Fresh training roads per iteration [-]."""
    iterations: int = 150
    """Gradient steps [-]."""
    lr: float = 5e-3
    """Adam's initial learning rate [-]."""
    lr_final: float = 2.5e-4
    """Learning rate at the last iteration (cosine decay from `lr`) [-]."""
    grad_clip: float = 1.0
    """Largest gradient norm (clipped above) [-]."""
    init_gain: float = 0.1
    """The output layer's initial weights are scaled by this (start near passive) [-]."""
    seed: int = 0
    """Seed of the initial weights and the training roads [-]."""
    validate_every: int = 10
    """Iterations between validations (and at the last one) [-]."""
    validation_roads: int = 50
    """Roads of the fixed validation set (`roads.seeds.validation_seeds`) [-]."""
    validation_steps: int | None = None
    """Control steps of a validation episode (the paper protocol's 1000: the episodes
    the evaluation scores); None = `steps` [-]."""
    select_on: str = "cells"
    """Keep the best actor by "objective" (the loss on the validation roads) or "cells"
    (the worst ratio of its reduction to the seed's over the four ISO E Table II cells,
    true time and seed-sampled: >= 1 meets all eight)."""
    checkpoint_every: int = 10
    """Iterations between checkpoints (and at the end) [-]."""
    torch_threads: int = 1
    """torch intra-op threads [-]."""
    minutes: float | None = None
    """Wall-clock budget [min], counted over resumes: stop after the first iteration past
    it; None = off."""

    def __post_init__(self) -> None:
        for name in _INT:
            object.__setattr__(self, name, _integer(name, getattr(self, name)))
        for name in _FLOAT:
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        for name in ("preset", "observation", "road_class", "select_on"):
            value = getattr(self, name)
            require(isinstance(value, str), name, value, "a string")
        for name, n in (("hidden", None), ("scales", 6)):
            value = getattr(self, name)
            ok = _is_seq(value) and len(value) >= 1 and (n is None or len(value) == n)
            require(ok, name, value, "a list of one or more integer widths, e.g. [64, 64]"
                    if n is None else f"a list of {n} numbers > 0")
        object.__setattr__(self, "hidden", tuple(_integer("hidden", v) for v in self.hidden))
        object.__setattr__(self, "scales", tuple(_real("scales", v) for v in self.scales))
        require(all(v >= 1 for v in self.hidden), "hidden", self.hidden, "widths >= 1")
        require(all(v > 0 for v in self.scales), "scales", self.scales, "numbers > 0")
        try:
            kind, _ = observations.parse(self.observation)
        except ValueError as exc:
            raise InputError(str(exc)) from None
        require(kind in KINDS, "observation", self.observation,
                f"a set of kind {', '.join(KINDS)}")
        require(self.road_class.strip().upper() in PAPER_CLASSES, "road_class",
                self.road_class, f"one of {', '.join(PAPER_CLASSES)}")
        for name in ("steps", "roads", "iterations", "validate_every", "validation_roads",
                     "checkpoint_every", "torch_threads"):
            require(getattr(self, name) >= 1, name, getattr(self, name), "an integer >= 1")
        require(self.validation_roads <= MAX_VALIDATION_ROADS, "validation_roads",
                self.validation_roads, f"an integer in 1..{MAX_VALIDATION_ROADS} (more would "
                "reach the evaluation roads' seeds)")
        require_seed(self.seed, "seed")
        require(self.init_from is None or (isinstance(self.init_from, str) and self.init_from),
                "init_from", self.init_from, "None or an APG run folder")
        for name in ("w_v", "w_a", "w_sampled", "hump_weight"):
            require(getattr(self, name) >= 0, name, getattr(self, name), "a number >= 0")
        require(self.w_v + self.w_a + self.w_sampled > 0, "w_v + w_a + w_sampled",
                self.w_v + self.w_a + self.w_sampled, "> 0 (something to minimise)")
        require(self.lr > 0, "lr", self.lr, "a number > 0")
        require(0 < self.lr_final <= self.lr, "lr_final", self.lr_final, f"in (0, lr = {self.lr}]")
        require(self.grad_clip > 0, "grad_clip", self.grad_clip, "a number > 0")
        require(self.init_gain > 0, "init_gain", self.init_gain, "a number > 0")
        require(self.select_on in SELECTIONS, "select_on", self.select_on,
                f"one of {', '.join(SELECTIONS)}")
        if self.validation_steps is not None:
            object.__setattr__(self, "validation_steps",
                               _integer("validation_steps", self.validation_steps))
            require(self.validation_steps >= 1, "validation_steps", self.validation_steps,
                    "an integer >= 1 or None")
        if self.minutes is not None:
            object.__setattr__(self, "minutes", _real("minutes", self.minutes))
            require(self.minutes > 0, "minutes", self.minutes, "a number > 0 or None")
        n_ahead = observations.preview_length(self.observation)
        # The autograd graph holds ~100 float64 tensors of (roads, 4..16) per step.
        # The adjoint's tape: ~100 float64 numbers per car and step, the first layer's
        # features and the road's observation too.
        features = 5 + n_ahead
        val = self.validation_steps or self.steps
        require_memory(8.0 * (100 + 2 * features + 2 * sum(self.hidden))
                       * (self.roads + 2) * self.steps
                       + 8.0 * (100 + 2 * features + 2 * sum(self.hidden))
                       * (self.validation_roads + 2) * val
                       + 8.0 * (self.roads + self.validation_roads)
                       * (max(self.steps, val) + n_ahead + 1) * 2,
                       f"roads = {self.roads}, steps = {self.steps}, validation_roads = "
                       f"{self.validation_roads} (the adjoint's tape)")

    def to_json(self) -> str:
        """The config as JSON (tuples become lists), for the run folder."""
        return json.dumps(dataclasses.asdict(self), indent=2)

    @classmethod
    def from_dict(cls, data: dict, source: str | None = None) -> APGConfig:
        """The config from `to_json` output; unknown keys and bad values are an `InputError`."""
        return config_from_dict(cls, data, source)


APG_PREVIEW = APGConfig()
"""The preview actor: state, x_r, ẋ_r and 1 s of road ahead → 64 → 64 → 2, trained by
backpropagation through the paper protocol's closed loop on fresh class-E paper roads,
loss mean|ẋ_b|/P_v + mean|ẍ_b|/P_a (true time), the best actor kept by the seed's ISO E
cells on 50 validation roads."""

APG = APGConfig(preset="apg", observation="state", hidden=(32, 32), roads=16, steps=300,
                iterations=100, lr=2e-2, lr_final=1e-3, w_a=0.6, validate_every=10,
                validation_steps=PAPER_STEPS, select_on="objective")
"""The causal actor: the state, x_r and ẋ_r → 32 → 32 → 2, trained from scratch on 16 fresh
class-E paper roads of 3 s (from rest) per iteration, loss mean|ẋ_b|/P_v +
0.6·mean|ẍ_b|/P_a (true time), the best actor kept by that loss on 50 validation roads of
the protocol's 1000 steps; about 10 CPU-s in all. Made to reach the authors' published
actor in both ISO E means fast (BENCHMARKS.md: benchmarks/apg_speed.py)."""

PRESETS: dict[str, APGConfig] = {"apg-preview": APG_PREVIEW, "apg": APG}
"""Named presets for ``suspensionlab train --preset``."""


def preset(name: str, **overrides) -> APGConfig:
    """A named preset with field overrides (validated)."""
    require(name in PRESETS, "preset", name, f"one of {', '.join(PRESETS)}")
    names = {f.name for f in fields(APGConfig)}
    for key in overrides:
        require(key in names, "config field", key, f"one of {', '.join(sorted(names))}")
    return dataclasses.replace(PRESETS[name], **overrides) if overrides else PRESETS[name]
