"""The car APG trainer's configuration (`cars`): one frozen, validated dataclass, its JSON
and its named presets, the recipes of the shipped ``pretrained-half`` and ``pretrained-full``.

Domain randomisation (`car_randomise`) is off by default: ``groups = 1``, every range (0, 0)
and no parameter spread train on the nominal car through the one closed loop, as the shipped
recipes did. Its fields are named as the envs' (`envs.EnvConfig`: ``actuator_lag``,
``actuator_delay``, ``sensor_noise``, ``spread``), each a (min, max) range drawn per group
of roads and iteration (a single number is the range (x, x)).
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, fields

from ...actuation.preview import PreviewModel
from ...common.limits import require_seed
from ...common.validation import InputError, require
from ...rollout import observations
from ...vehicle.spread import ParameterSpread, spread_from_spec
from ..ddpg.presets import _integer, _is_seq, _real, config_from_dict
from . import comfort

_INT = ("roads", "steps", "substeps", "iterations", "torch_threads", "init_iterations",
        "init_epochs", "groups", "checkpoint_every")
_FLOAT = ("lr", "grad_clip", "init_gain", "hump_fraction")


@dataclass(frozen=True)
class CarAPGConfig:
    """Everything that defines a car APG run."""

    vehicle: str = "half"
    """"half" or "full" (the seed's actuator per corner)."""
    observation: str = "state"
    """The actor's observation set (`rollout.observations`): ``state`` or
    ``state-preview:N`` (the state and N road samples ahead of each corner, one control step
    apart, off the training road's grid)."""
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
    """The objective's weights (`comfort.Weights`; from JSON or ``--set`` a mapping)."""
    init_law: str | None = None
    """A named law (`controllers.registry.make_controller`'s name, e.g. "lqr" or, for a
    ``state-preview:50`` actor, "preview-lqr") the actor is first fitted to by behaviour
    cloning in its own closed loop (`CarAPGTrainer.imitate`), so the gradient steps start
    from it; None starts near passive. The law reads the actor's
    observation set, or ``state`` when the actor reads ``state-preview:N`` (the law is given
    the state columns of it)."""
    init_iterations: int = 4
    """The law drives the roads of iterations 0 … init_iterations − 1 for the cloning data
    [-]."""
    init_epochs: int = 1500
    """Adam steps of the cloning fit, batches of `cars.IMITATION_BATCH` samples [-]."""
    seed: int = 0
    """Seed of the initial weights, the training roads and the randomisation draws [-]."""
    torch_threads: int = 1
    """torch intra-op threads [-] (a new run: at most this machine's cores)."""
    groups: int = 1
    """Groups the iteration's roads are split into, each driven through its own closed loop
    with its own draw of the ranges below (`car_randomise`) [-], 1 <= groups <= roads."""
    actuator_lag: tuple[float, float] = (0.0, 0.0)
    """Range of the actuator's first-order lag time constant τ [s], drawn per group."""
    actuator_delay: tuple[int, int] = (0, 0)
    """Range of the actuator's transport delay [control steps], drawn per group (integers,
    both ends included)."""
    sensor_noise: tuple[float, float] = (0.0, 0.0)
    """Range of the sensor noise level, drawn per group: σ of each measured observation
    column as a fraction of that column's RMS on the passive run of iteration 0's roads
    (the relative noise of the DDPG ``fast-robust`` preset, `SensorModel.relative`) [-]."""
    spread: ParameterSpread | None = None
    """Parameter spread drawn per group (`vehicle.spread`: names joined by "+", a mapping of
    `ParameterSpread`'s fields, or None): the sprung mass with its inertias, every tyre's
    stiffness and every damper scaled, as the envs draw a car per episode."""
    preview: PreviewModel | None = None
    """The preview sensor of a ``state-preview:N`` actor (`actuation.PreviewModel`, or a
    mapping of its fields: basis, spacing, noise, bias, range, beyond); None = the ideal
    preview, the samples off the road grid. Its noise is drawn per iteration and road
    (`cars.PREVIEW_STREAM`)."""
    checkpoint_every: int = 5
    """Iterations between a run folder's checkpoints (and at the end) [-]."""
    preset: str | None = None
    """Name of the preset this config started from (informational)."""

    def __post_init__(self) -> None:
        for name in _INT:
            object.__setattr__(self, name, _integer(name, getattr(self, name)))
        for name in _FLOAT:
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        require(self.vehicle in ("half", "full"), "vehicle", self.vehicle, "half or full")
        for name in _INT:
            require(getattr(self, name) >= 1, name, getattr(self, name), "an integer >= 1")
        require(0.0 <= self.hump_fraction <= 1.0, "hump_fraction", self.hump_fraction,
                "a number in [0, 1]")
        require(self.lr > 0 and self.grad_clip > 0 and self.init_gain > 0, "lr, grad_clip, "
                "init_gain", (self.lr, self.grad_clip, self.init_gain), "numbers > 0")
        require_seed(self.seed, "seed")
        try:
            kind, _ = observations.parse(self.observation)
        except ValueError as exc:
            raise InputError(str(exc)) from None
        require(kind in ("state", "state-preview"), "observation", self.observation,
                "state or state-preview:N")
        if self.init_law is not None:
            from ...controllers.names import CAR_NAMES, CLASSIC_NAMES, PREVIEW_NAMES

            laws = [n for n in (*CLASSIC_NAMES, *PREVIEW_NAMES, *CAR_NAMES) if n != "passive"]
            require(self.init_law in laws, "init_law", self.init_law,
                    f"one of {', '.join(laws)} (or None: start near passive)")
        ok = _is_seq(self.hidden) and len(self.hidden) >= 1
        require(ok, "hidden", self.hidden, "one or more integer widths >= 1")
        object.__setattr__(self, "hidden", tuple(_integer("hidden", h) for h in self.hidden))
        require(all(h >= 1 for h in self.hidden), "hidden", self.hidden,
                "one or more integer widths >= 1")
        object.__setattr__(self, "weights", _weights(self.weights))
        require(self.groups <= self.roads, "groups", self.groups,
                f"an integer in 1..roads = {self.roads}")
        object.__setattr__(self, "actuator_lag", _range("actuator_lag", self.actuator_lag,
                                                        _real, "time constants [s]"))
        object.__setattr__(self, "actuator_delay", _range(
            "actuator_delay", self.actuator_delay, _integer, "integer control steps"))
        require(self.actuator_delay[1] < self.steps, "actuator_delay", self.actuator_delay,
                f"delays below the episode's {self.steps} steps")
        object.__setattr__(self, "sensor_noise", _range("sensor_noise", self.sensor_noise,
                                                        _real, "fractions of the RMS"))
        object.__setattr__(self, "spread", spread_from_spec(self.spread))
        if self.spread is not None:
            from ...vehicle.registry import make_vehicle

            self.spread.check(make_vehicle(self.vehicle).params)
        object.__setattr__(self, "preview", _preview(self.preview, self.observation))
        require(self.preset is None or isinstance(self.preset, str), "preset", self.preset,
                "None or a preset's name")

    @property
    def randomised(self) -> bool:
        """True if the loss runs over groups of draws (`car_randomise`), False for the one
        nominal closed loop."""
        return (self.groups > 1 or self.spread is not None
                or any(v != 0 for v in (*self.actuator_lag, *self.actuator_delay,
                                        *self.sensor_noise)))

    def to_json(self) -> str:
        """The config as JSON (tuples become lists, the weights and spread mappings)."""
        return json.dumps(dataclasses.asdict(self), indent=2)

    @classmethod
    def from_dict(cls, data: dict, source: str | None = None) -> CarAPGConfig:
        """The config from `to_json` output; unknown keys and bad values are an `InputError`."""
        return config_from_dict(cls, data, source)


def _range(name: str, value: object, kind, what: str) -> tuple:
    """A (min, max) range with 0 <= min <= max: a pair, or one number x for (x, x)."""
    pair = tuple(value) if _is_seq(value) else (value, value)
    require(len(pair) == 2, name, value, f"a range [min, max] of {what}, or one number")
    lo, hi = (kind(name, v) for v in pair)
    require(0 <= lo <= hi, name, value, f"a range [min, max] of {what} with 0 <= min <= max")
    return lo, hi


def _preview(value: object, observation: str) -> PreviewModel | None:
    """A non-ideal `PreviewModel` (from an instance or a mapping of its fields) for a preview
    observation, or None (the ideal preview)."""
    if value is None:
        return None
    names = [f.name for f in fields(PreviewModel) if f.name != "seed"]
    if isinstance(value, dict):
        bad = sorted(set(value) - set(names) - {"seed"}, key=str)
        require(not bad, "preview", value, f"a mapping of {', '.join(names)}")
        value = PreviewModel(**value)
    require(isinstance(value, PreviewModel), "preview", value,
            f"None or a mapping of {', '.join(names)}")
    if value.ideal:
        return None
    require(observations.preview_length(observation) > 0, "preview", value,
            f"None for the observation {observation!r} (it reads no preview)")
    return value


def _weights(value: object) -> comfort.Weights:
    """`comfort.Weights` from an instance or a mapping of its fields; each finite and >= 0,
    their sum > 0."""
    names = [f.name for f in fields(comfort.Weights)]
    if isinstance(value, dict):
        bad = sorted(set(value) - set(names), key=str)
        require(not bad, "weights", value, f"a mapping of {', '.join(names)}")
        value = comfort.Weights(**value)
    require(isinstance(value, comfort.Weights), "weights", value,
            f"a mapping of {', '.join(names)}")
    w = {n: _real(f"weights.{n}", getattr(value, n)) for n in names}
    require(all(v >= 0 for v in w.values()) and math.fsum(w.values()) > 0, "weights", w,
            "numbers >= 0, not all 0")
    return comfort.Weights(**w)


APG_HALF = CarAPGConfig(
    preset="apg-half", vehicle="half", hidden=(64, 64), init_law="lqr", lr=2e-3,
    weights=comfort.Weights(seat=1.0, rotation=0.1, deflection=0.4, tyre=0.1))
"""The recipe of the shipped ``pretrained-half``: the half car's LQR cloned, then 80
iterations of 12 standard-mix roads × 400 steps (2 road samples per step), seat a_w 1, pitch
0.1, RMS deflection 0.4, RMS tyre load 0.1, a 64 × 64 actor on ``state``."""

APG_FULL = dataclasses.replace(
    APG_HALF, preset="apg-full", vehicle="full",
    weights=comfort.Weights(seat=1.0, rotation=0.1, deflection=0.5, tyre=0.1))
"""The recipe of the shipped ``pretrained-full``: `APG_HALF` on the full car with the RMS
deflection weight 0.5 (pitch and roll 0.1 each)."""

PRESETS: dict[str, CarAPGConfig] = {"apg-half": APG_HALF, "apg-full": APG_FULL}
"""Named presets for ``suspensionlab train --preset``."""


def preset(name: str, **overrides) -> CarAPGConfig:
    """A named preset with field overrides (validated); a ``weights`` mapping overrides the
    preset's weights term by term."""
    require(name in PRESETS, "preset", name, f"one of {', '.join(PRESETS)}")
    names = {f.name for f in fields(CarAPGConfig)}
    for key in overrides:
        require(key in names, "config field", key, f"one of {', '.join(sorted(names))}")
    base = PRESETS[name]
    if isinstance(overrides.get("weights"), dict):
        overrides["weights"] = {**dataclasses.asdict(base.weights), **overrides["weights"]}
    return dataclasses.replace(base, **overrides) if overrides else base
