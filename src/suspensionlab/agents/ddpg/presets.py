"""The trainer's configuration: one frozen dataclass and the named presets PAPER and FAST.

An *episode* of the trainer is one round of `envs` parallel episodes on
fresh roads (with ``envs = 1``, the seed's episode). Episode numbers are
1-based, as in the seed's noise schedule.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field, fields

from ...common.limits import format_bytes, require_memory, require_seed, require_threads
from ...common.validation import InputError, require
from ...roads.paper import PAPER_STEPS
from ...roads.seeds import MAX_VALIDATION_ROADS
from ...rollout import observations
from ...rollout.rewards import RewardConfig, RewardWeights, check_weights
from .noise import NOISE_KINDS, check_schedule

SELECTIONS = ("velocity", "claims", "comfort")
"""Validation scores a run can keep its best actor by (`validation.score`)."""
REWARDS = ("paper", "velocity_acceleration", "comfort")
"""Rewards the trainer knows how to pass to the env (`rollout.rewards`)."""
REWARD_FIELDS = tuple(f.name for f in fields(RewardWeights))
"""`DDPGConfig` fields that are `rollout.rewards.RewardWeights`' (the env's reward weights)."""


_INT_FIELDS = ("steps", "envs", "episodes", "seed", "batch_size", "buffer_size",
               "learning_starts", "validate_every", "validation_roads", "checkpoint_every",
               "torch_threads")
_FLOAT_FIELDS = (*REWARD_FIELDS, "actor_lr", "critic_lr", "gamma", "tau", "updates_per_step",
                 "ou_theta")
_STR_FIELDS = ("preset", "env_id", "observation", "reward", "noise", "select_on")


def _show(value: object) -> str:
    try:
        text = repr(value)
    except ValueError:                          # an int too long to print
        text = f"<{type(value).__name__}>"
    return text if len(text) <= 80 else text[:77] + "..."


def _check(ok: bool, name: str, value: object, allowed: str) -> None:
    if not ok:
        raise InputError(f"{name} = {_show(value)}: must be {allowed}")


def _is_seq(value: object) -> bool:
    return isinstance(value, (list, tuple))


def _integer(name: str, value: object) -> int:
    """`value` as an int: an int (not bool) or an integral finite float; else InputError."""
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        value = int(value)
    _check(isinstance(value, int) and not isinstance(value, bool), name, value, "an integer")
    return value


def _real(name: str, value: object) -> float:
    """`value` as a finite float: an int or float, not bool, not nan/inf; else InputError."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and (
        abs(value) <= 1e308 if isinstance(value, int) else math.isfinite(value))
    _check(ok, name, value, "a finite number")
    return float(value)


TRAINER_ENV_FIELDS = ("max_steps", "reward", "observation")
"""Env fields the trainer sets itself (from `steps`, `reward` and `observation`), not
through `env`."""


def check_env(env: object) -> None:
    """`InputError` unless `env` is a dict of `EnvConfig` fields with allowed values."""
    from ...envs.config import EnvConfig

    _check(isinstance(env, dict), "env", env, "a dict of EnvConfig fields, e.g. "
           "{'actuator_delay': 2}")
    names = {f.name for f in fields(EnvConfig)} - set(TRAINER_ENV_FIELDS)
    bad = sorted(str(k) for k in env if k not in names)
    require(not bad, "env field", ", ".join(bad), f"one of {', '.join(sorted(names))}")
    try:
        EnvConfig(**env)
    except InputError as exc:
        raise InputError(f"env: {exc}") from None


@dataclass(frozen=True)
class DDPGConfig:
    """Everything that defines a training run; the defaults are the seed's Table I."""

    preset: str = "paper"
    """Name of the preset this config started from (informational)."""
    env_id: str = "suspensionlab/QuarterCarPaper-v0"
    """Gymnasium id of the env (`gymnasium.make_vec` builds `envs` of it)."""
    observation: str = "paper"
    """The actor's observation set (`rollout.observations`): the seed's ``paper``, or
    e.g. ``preview:N`` (paper + N road samples ahead, one control step apart)."""
    reward: str = "paper"
    """Env reward (`rollout.rewards`): "paper" −w_v·|ẋ_b(t+1)|, "velocity_acceleration"
    −(w_v·|ẋ_b(t+1)| + w_a·|ẍ_b(t)|), or "comfort" −(w_c·a_w + w_travel·travel excess +
    w_travel2·(Δ/travel_limit)² + w_tyre·tyre-load excess), a_w the seat's Wk vertical with
    the We pitch and roll on a car."""
    w_v: float = RewardWeights.w_v
    """Weight of |ẋ_b| in the reward [s/m]."""
    w_a: float = RewardWeights.w_a
    """Weight of |ẍ_b| in the reward [s²/m] (velocity_acceleration only)."""
    w_c: float = RewardWeights.w_c
    """Weight of the weighted seat acceleration a_w [s²/m] (comfort only)."""
    travel_limit: float = RewardWeights.travel_limit
    """Deflection scale Δ_lim of the travel terms [m] (comfort only)."""
    w_travel: float = RewardWeights.w_travel
    """Weight of the travel excess max(0, |Δ| − Δ_lim)/Δ_lim, worst corner [-] (comfort)."""
    w_travel2: float = RewardWeights.w_travel2
    """Weight of the quadratic travel term (Δ/Δ_lim)², corner mean [-] (comfort only)."""
    w_tyre: float = RewardWeights.w_tyre
    """Weight of the tyre-load excess max(0, |F_t| − F_static)/F_static, worst corner [-]
    (comfort only)."""
    steps: int = PAPER_STEPS
    """Control steps per episode (0.01 s each in the paper env) [-]."""
    envs: int = 1
    """Parallel envs; one trainer episode is one round of `envs` episodes [-]."""
    episodes: int = 700
    """Trainer episodes (rounds) [-]."""
    seed: int = 0
    """Seed of the weights, the noise, the replay sampling and the training roads [-]."""
    actor_hidden: tuple[int, ...] = (16, 16)
    """Actor hidden widths (obs → 16 → 16 → 2, ReLU, tanh) [-]."""
    critic_hidden: tuple[int, ...] = (32, 32)
    """Critic hidden widths ([obs, action] → 32 → 32 → 1, ReLU) [-]."""
    obs_scale: tuple[float, ...] | None = None
    """Fixed observation scale inside the networks [1/unit]: one value per component, or
    one per block of the observation set (`trainer.block_scale`); None = 1."""
    actor_lr: float = 1e-4
    """Adam learning rate of the actor [-]."""
    critic_lr: float = 1e-3
    """Adam learning rate of the critic [-]."""
    batch_size: int = 512
    """Transitions per gradient step [-]."""
    buffer_size: int = 100_000
    """Replay capacity in transitions [-]."""
    gamma: float = 0.95
    """Discount per step [-]."""
    tau: float = 0.01
    """Soft-update weight on the online network, θ' ← (1 − τ)θ' + τθ (the seed writes 0.99,
    the weight on the old target) [-]."""
    updates_per_step: float = 1.0
    """Gradient steps per vector-env step once `learning_starts` transitions are stored [-]."""
    learning_starts: int = 512
    """Stored transitions before the first gradient step (the seed: one batch) [-]."""
    noise: str = "gaussian"
    """Exploration noise: "gaussian" (the seed's text) or "ou" (the authors' code)."""
    noise_schedule: tuple[tuple[int, float], ...] = ((1, 0.5), (100, 0.3), (200, 0.15),
                                                     (500, 0.05))
    """(first episode, σ) pairs: σ of the noise from that episode on [-]."""
    ou_theta: float = 0.15
    """Mean reversion of the OU noise [1/s] (its time step is the env's dt)."""
    validate_every: int = 10
    """Episodes between validations of the deterministic actor (and at the last one) [-]."""
    validation_roads: int = 20
    """Roads of the fixed validation set (`seeds.validation_seeds`) [-]."""
    select_on: str = "velocity"
    """Validation score the best actor is kept by: "velocity" (−Δ mean|ẋ_b| %), "claims"
    (min of the two reductions over the seed's ISO E claims, >= 1 meets both) or "comfort"
    (−Δ seat a_w % − max(0, Δ RMS deflection %): comfort at no more travel)."""
    checkpoint_every: int = 10
    """Episodes between checkpoints (and at the end) [-]."""
    save_replay: bool = True
    """Store the replay buffer in checkpoints (else a resumed run restarts it empty)."""
    torch_threads: int = 1
    """torch intra-op threads (1 is fastest for these small networks on 2 cores) [-]."""
    minutes: float | None = None
    """Wall-clock budget [min]: stop after the first episode that ends past it; None = off."""
    env: dict = field(default_factory=dict)
    """`envs.EnvConfig` fields the training env gets on top of `env_id`'s (realism and
    robust training: ``actuator_delay``, ``actuator_lag``, ``sensor_noise``, ...; not
    ``max_steps``, ``reward`` or ``observation``, set by `steps`, `reward` and
    `observation`); validated with the env's
    own checks. The validation roads are driven nominally (without them)."""

    def __post_init__(self) -> None:
        # Types first (values from --set and config.json may be anything), then ranges.
        # An integral float (1e6 from --set) counts as an integer; a bool is never a number.
        for name in _INT_FIELDS:
            object.__setattr__(self, name, _integer(name, getattr(self, name)))
        for name in _FLOAT_FIELDS:
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        for name in _STR_FIELDS:
            value = getattr(self, name)
            _check(isinstance(value, str), name, value, "a string")
        _check(isinstance(self.save_replay, bool), "save_replay", self.save_replay,
               "true or false")
        for name in ("actor_hidden", "critic_hidden"):
            value = getattr(self, name)
            _check(_is_seq(value) and len(value) >= 1, name, value,
                   "a list of one or more integer widths >= 1, e.g. [16, 16]")
            object.__setattr__(self, name, tuple(_integer(name, v) for v in value))
        if self.obs_scale is not None:
            _check(_is_seq(self.obs_scale) and len(self.obs_scale) >= 1, "obs_scale",
                   self.obs_scale, "None or a list of finite numbers > 0")
            scale = tuple(_real("obs_scale", v) for v in self.obs_scale)
            _check(all(v > 0 for v in scale), "obs_scale", self.obs_scale,
                   "None or a list of finite numbers > 0")
            object.__setattr__(self, "obs_scale", scale)
        sched = self.noise_schedule
        allowed = "a list of (start episode, sigma) pairs, e.g. [[1, 0.5], [100, 0.3]]"
        _check(_is_seq(sched) and len(sched) >= 1 and
               all(_is_seq(p) and len(p) == 2 for p in sched), "noise_schedule", sched, allowed)
        object.__setattr__(self, "noise_schedule", tuple(
            (_integer("noise_schedule start", a), _real("noise_schedule sigma", b))
            for a, b in sched))
        if self.minutes is not None:
            object.__setattr__(self, "minutes", _real("minutes", self.minutes))
        for name in ("steps", "envs", "episodes", "batch_size", "buffer_size",
                     "validate_every", "validation_roads", "checkpoint_every", "torch_threads",
                     "learning_starts"):
            value = getattr(self, name)
            require(value >= 1, name, value, "an integer >= 1")
        require_seed(self.seed, "seed")
        for name in ("actor_lr", "critic_lr", "updates_per_step"):
            value = getattr(self, name)
            require(value > 0, name, value, "a finite number > 0")
        require(self.ou_theta >= 0, "ou_theta", self.ou_theta, "a finite number >= 0")
        for name in ("actor_hidden", "critic_hidden"):
            widths = list(getattr(self, name))
            require(all(h >= 1 for h in widths), name, widths, "one or more widths >= 1")
        require(self.validation_roads <= MAX_VALIDATION_ROADS, "validation_roads",
                self.validation_roads, f"an integer in 1..{MAX_VALIDATION_ROADS} (more would "
                "reach the evaluation roads' seeds)")
        require(0 <= self.gamma < 1, "gamma", self.gamma, "in [0, 1)")
        require(0 < self.tau <= 1, "tau", self.tau, "in (0, 1]")
        try:
            observations.parse(self.observation)
        except ValueError as exc:
            raise InputError(str(exc)) from None
        require(self.reward in REWARDS, "reward", self.reward, f"one of {', '.join(REWARDS)}")
        check_weights(self, prefix="")
        require(self.noise in NOISE_KINDS, "noise", self.noise,
                f"one of {', '.join(NOISE_KINDS)}")
        require(self.select_on in SELECTIONS, "select_on", self.select_on,
                f"one of {', '.join(SELECTIONS)}")
        check_schedule(self.noise_schedule)
        require(self.minutes is None or self.minutes > 0, "minutes", self.minutes,
                "a number > 0 or None")
        check_env(self.env)
        object.__setattr__(self, "env", {k: tuple(v) if isinstance(v, list) else v
                                         for k, v in self.env.items()})

    @property
    def reward_config(self) -> RewardConfig:
        """The env's reward of this config (`rollout.rewards.RewardConfig`)."""
        return RewardConfig(name=self.reward, **{k: getattr(self, k) for k in REWARD_FIELDS})

    def to_json(self) -> str:
        """The config as JSON (tuples become lists), for the run folder."""
        return json.dumps(dataclasses.asdict(self), indent=2)

    @classmethod
    def from_dict(cls, data: dict, source: str | None = None) -> DDPGConfig:
        """The config from `to_json` output; unknown keys and bad values are an `InputError`
        (prefixed with `source`, e.g. the config file's path, when given)."""
        return config_from_dict(cls, data, source, list_allowed=True)


def config_from_dict(cls, data: object, source: str | None = None,
                     list_allowed: bool = False):
    """A trainer's config dataclass `cls` from its `to_json` output: one `InputError` line
    (prefixed with `source`) for a non-object, unknown keys (with `list_allowed`, naming the
    allowed ones) or a bad value."""
    where = f"{source}: " if source else ""
    name = cls.__name__
    if not isinstance(data, dict):
        raise InputError(f"{where}holds a {type(data).__name__}: must be a JSON object of "
                         f"{name} fields")
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - names, key=str)
    if unknown:
        allowed = f" (allowed: {', '.join(sorted(names))})" if list_allowed else ""
        raise InputError(f"{where}config keys {unknown}: not fields of {name}{allowed}")
    try:
        return cls(**data)
    except InputError as exc:
        raise InputError(f"{where}{exc}") from None


PAPER = DDPGConfig()
"""The seed's Table I: 700 episodes of 1000 steps on fresh class-E roads of the authors'
generator, one env, reward −0.1·|ẋ_b|, Gaussian noise σ 0.5/0.3/0.15/0.05 from episodes
1/100/200/500, Adam 1e-4/1e-3, batch 512, buffer 1e5, γ 0.95, τ 0.01, one gradient step
per env step; mean-reduced losses, no actor action bonus, no done at time limits. The
actor kept is the best on 20 validation roads by mean |ẋ_b| (validated every 10 episodes),
not the authors' best training return."""

FAST = dataclasses.replace(
    PAPER, preset="fast", envs=32, episodes=30, reward="velocity_acceleration",
    obs_scale=(10.0, 4.0, 3.0, 10.0, 4.0, 3.0), actor_lr=1e-3, critic_lr=3e-3,
    batch_size=1024, buffer_size=1_000_000, learning_starts=1024,
    noise_schedule=((1, 0.5), (5, 0.3), (10, 0.15), (16, 0.1), (22, 0.05)),
    validate_every=1, select_on="claims", checkpoint_every=5, minutes=5.0)
"""Tuned for wall-clock on 2 CPU cores: the seed's networks, observation, γ, τ and
Gaussian noise; 32 envs in parallel, one gradient step of 1024 transitions per vector step
(an update-to-data ratio of 1/32), Adam 1e-3 / 3e-3, a 1e6 buffer, 30 rounds with the noise
schedule compressed to them; reward −(w_v·|ẋ_b(t+1)| + w_a·|ẍ_b(t)|) at `RewardWeights`'
defaults, 0.1 s/m and 0.01 s²/m (a velocity-only reward trades acceleration away); the
observation scaled by about 1/std of each velocity on passive class-E roads (10, 4, 3 s/m);
validation every round on 20 roads, the best actor kept by the seed's two ISO E claims; a
5-minute wall-clock cap (about 72 s on a quiet 2-core machine, BENCHMARKS.md; a run that
hits the cap stops early, so only then does its result depend on the machine's speed)."""

FAST_HALF = dataclasses.replace(FAST, preset="fast-half", env_id="suspensionlab/HalfCar-v1",
                                select_on="velocity")
"""`FAST` on the half car (`HalfCar-v1`: CommonRoad vehicle 1, ISO B–D at 20 m/s): the
actor reads the seed's six velocities per axle (12) and sets (c_a, k_a) per axle (4);
the observation scale applies per block to every corner; the best actor is kept on the
validation roads' mean |ẋ_b| (the seed's ISO E claims are a quarter car's)."""

FAST_FULL = dataclasses.replace(FAST_HALF, preset="fast-full", env_id="suspensionlab/FullCar-v1")
"""`FAST_HALF` on the full car (`FullCar-v1`): 24 observations, 8 actions."""

PREVIEW_SCALE = 40.0
"""Scale of the preview block [1/m]: about 1/std of x_r(t + j·dt) − x_r(t) on the seed's
class-E roads at 1 m/s for j = 10..50 (0.013–0.029 m)."""

FAST_PREVIEW = dataclasses.replace(
    FAST, preset="fast-preview", observation="preview:50",
    obs_scale=(*FAST.obs_scale, PREVIEW_SCALE))
"""`FAST` with road preview: the seed's six velocities and the 50 road heights ahead,
x_r(t + j·dt) − x_r(t) for j = 1..50 (0.5 s, 0.5 m at the paper's 1 m/s; the hump takes
0.5 s to cross), scaled by `PREVIEW_SCALE`. Other horizons: ``--set
observation=preview:N`` (the seven block scales apply to any N)."""

ROBUST_NOISE_FRACTION = 0.02
"""Sensor noise of `FAST_ROBUST` as a fraction of each observation column's passive RMS."""
PAPER_E_PASSIVE_RMS = (0.1043, 0.2651, 0.3293, 0.1043, 0.2649, 0.3292)
"""Passive RMS of the ``paper`` observation's six columns [m/s] on the seed's class-E roads
at 1 m/s (`rollout.simulate.observation_rms` on ``paper_iso_road("E", default_rng(s))``,
s = 0..3, 1000 steps of 0.01 s): the scale of `FAST_ROBUST`'s sensor noise."""

FAST_ROBUST = dataclasses.replace(
    FAST, preset="fast-robust",
    env={"actuator_delay": 2, "actuator_lag": 0.005,
         "sensor_noise": tuple(round(ROBUST_NOISE_FRACTION * v, 5)
                               for v in PAPER_E_PASSIVE_RMS)})
"""`FAST` trained on an imperfect car: the setting realised 2 control steps (20 ms) late
through a 5 ms first-order lag, and Gaussian sensor noise of 2 % of each observation
column's passive RMS (`PAPER_E_PASSIVE_RMS`) on what the actor reads; validation (the
best actor kept) on the nominal car. The middle of the robustness protocol's grid
(`evaluation.robustness`)."""

PRESETS: dict[str, DDPGConfig] = {"paper": PAPER, "fast": FAST, "fast-half": FAST_HALF,
                                  "fast-full": FAST_FULL, "fast-preview": FAST_PREVIEW,
                                  "fast-robust": FAST_ROBUST}
"""Named presets for ``suspensionlab train --preset``."""


def memory_estimate(config: DDPGConfig, obs_dim: int = 6) -> float:
    """Bytes a run of `config` allocates, roughly: the replay ring (float32 rows of
    2·obs + 4), the networks with their targets and Adam moments (5 copies of each
    parameter), a batch's activations, and per env and per validation road its
    episode roads and state (~32 float64 per step; 10 m of paper road per episode)."""
    def params(sizes: list[int]) -> int:
        return sum((a + 1) * b for a, b in zip(sizes[:-1], sizes[1:], strict=True))

    net = params([obs_dim, *config.actor_hidden, 2]) + params(
        [obs_dim + 2, *config.critic_hidden, 1])
    widest = max(config.actor_hidden + config.critic_hidden)
    return (4.0 * config.buffer_size * (2 * obs_dim + 4) + 4.0 * 5 * net
            + 4.0 * 8 * config.batch_size * widest
            + 8.0 * 32 * (config.envs + config.validation_roads) * (config.steps + 1))


def check_size(config: DDPGConfig) -> None:
    """Raise `InputError` if a new run of `config` cannot fit this machine: its memory
    (before building it) and its torch threads (`common.limits.require_threads`)."""
    require_threads(config.torch_threads, "torch_threads")
    require_memory(memory_estimate(config),
                   f"buffer_size = {config.buffer_size}, envs = {config.envs}, validation_roads "
                   f"= {config.validation_roads}, steps = "
                   f"{config.steps}, batch_size = {config.batch_size}, hidden widths "
                   f"{list(config.actor_hidden)}/{list(config.critic_hidden)} (replay buffer "
                   f"{format_bytes(4.0 * config.buffer_size * 16)})")


def preset(name: str, **overrides) -> DDPGConfig:
    """A named preset with field overrides (validated)."""
    require(name in PRESETS, "preset", name, f"one of {', '.join(PRESETS)}")
    names = {f.name for f in fields(DDPGConfig)}
    for key in overrides:
        require(key in names, "config field", key, f"one of {', '.join(sorted(names))}")
    return dataclasses.replace(PRESETS[name], **overrides) if overrides else PRESETS[name]
