"""The sweep file (TOML): what to train, over which space, evaluated how, on what resources.

::

    [sweep]
    name = "fast-lr"          # label of the sweep
    trainer = "ddpg"          # ddpg (our trainer) or sb3:td3, sb3:sac, sb3:ppo, sb3:ddpg
    preset = "fast"           # ddpg: the DDPGConfig preset; sb3: the env preset (paper, iso)
    search = "grid"           # grid: every combination; random: `samples` draws
    samples = 8               # random only: configurations drawn
    seed = 0                  # seeds the random draws and the bootstrap
    budget_s = 100.0          # training time budget per trial [s] (ddpg: as minutes)
    clock = "wall"            # what budget_s and the curve's times count: wall or cpu (the
                              # trial process's CPU time: a dedicated core's wall-clock)

    [set]                     # fixed fields: DDPGConfig fields (any --set of train), or for
    episodes = 10             # sb3: timesteps, n_envs and the algorithm's keyword arguments
    envs = 8

    [env]                     # sb3 only: EnvConfig fields of the env (max_steps, reward, ...)

    [space]                   # searched fields; grid: a list of values per field; random:
    actor_lr = [1e-4, 3e-4]   # a list (choice) or {uniform = [lo, hi]}, {loguniform = [lo, hi]}
    seed = [0, 1, 2]          # seeds are a field like any other; results aggregate over them

    [evaluation]
    protocol = "paper"        # evaluation.protocols: paper or standard
    k = 10                    # roads per scenario
    select = "iso_E.mean_abs_v_b"   # the metric (% vs passive, lower is better) that picks the best
    curve_every_s = 10.0      # keep the policy every 10 s of training (0: no curve) ...
    curve_steps = [96000]     # ... and at these env-step counts; evaluated after training
    curve_k = 20              # on the first 20 ISO E roads of the paper protocol
    thresholds = {beat_passive_30 = -30.0, beat_authors = -36.12}   # % velocity: time to reach

    [resources]
    cpus_per_trial = 1        # Ray CPUs per trial; the trial's kernel and torch threads

Every field is checked when the file is read (`InputError`: file, field, value, allowed).
The file is read by `common.reading` (a named pipe, a device or a folder is refused, and
so is a file over `common.reading.MAX_TEXT_BYTES`). The spec a sweep folder keeps
(``sweep.json``, `SweepSpec.to_json`) is checked the same way when it is read back
(`SweepSpec.from_json`): a damaged one is one line naming the file and what is wrong.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..common.limits import MAX_SEED
from ..common.reading import parse_json, read_text
from ..common.validation import InputError

TRAINERS = ("ddpg", "sb3:td3", "sb3:sac", "sb3:ppo", "sb3:ddpg")
"""Trainers a sweep can run."""
SEARCHES = ("grid", "random")
SECTIONS = ("sweep", "set", "env", "space", "evaluation", "resources")
SB3_ENV_PRESETS = ("paper", "iso")
DISTRIBUTIONS = ("uniform", "loguniform")
MAX_TRIALS = 10_000
MAX_CPUS_PER_TRIAL = 1024
"""Most Ray CPUs one trial may ask for (the machine's or cluster's count is checked when
the sweep starts, `runner.check_cpus`)."""
"""Most trials one sweep may expand to."""


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, checked sweep file."""

    name: str
    """Label of the sweep."""
    trainer: str
    """One of `TRAINERS`."""
    preset: str
    """ddpg: the DDPGConfig preset; sb3: the env preset."""
    search: str
    """grid or random."""
    samples: int
    """random: configurations drawn."""
    seed: int
    """Seeds the random search and the bootstrap intervals."""
    fixed: dict[str, Any] = field(default_factory=dict)
    """The [set] table: fields every trial has."""
    env: dict[str, Any] = field(default_factory=dict)
    """The [env] table (sb3): EnvConfig fields."""
    space: dict[str, Any] = field(default_factory=dict)
    """The [space] table: searched fields."""
    protocol: str = "paper"
    """Evaluation protocol."""
    k: int = 10
    """Roads per scenario of the evaluation."""
    select: str = ""
    """Metric that picks the best configuration ("" = the first scenario's mean |ẋ_b|)."""
    cpus_per_trial: int = 1
    """Ray CPUs per trial, and the trial's thread count."""
    budget_s: float = 0.0
    """Training time budget per trial [s] (0: none; ddpg: `minutes` = budget_s / 60)."""
    clock: str = "wall"
    """What `budget_s` and the curve's times count: "wall" (wall-clock) or "cpu" (the trial
    process's CPU time; with one thread per trial, the wall-clock of a dedicated core)."""
    curve_every_s: float = 0.0
    """Seconds of training between learning-curve points (0: no points by time)."""
    curve_steps: tuple[int, ...] = ()
    """Env-step marks of the learning curve."""
    curve_k: int = 20
    """ISO E roads each curve point is evaluated on."""
    thresholds: dict[str, float] = field(default_factory=dict)
    """Name -> % change of ISO E mean |ẋ_b|: the wall-clock to reach each is recorded."""
    source: str = ""
    """The file it was read from."""

    def to_json(self) -> str:
        """The spec as JSON (saved in the sweep folder)."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        return json.dumps(d, indent=2, sort_keys=True, default=str)

    @property
    def tracks_curve(self) -> bool:
        """Whether trials record a learning curve."""
        return self.curve_every_s > 0 or bool(self.curve_steps)

    @classmethod
    def from_json(cls, text: str, source: str = "sweep.json") -> SweepSpec:
        """The spec `to_json` wrote, checked as the sweep file was (`parse_spec`, without
        building each trial's config): `InputError` naming `source` for text that is not
        JSON, not an object, or has a missing, unknown or bad field."""
        what = "the spec a sweep folder keeps (written by suspensionlab sweep --out)"
        d = parse_json(text, source, what)
        if not isinstance(d, dict):
            raise InputError(f"{source}: a JSON {type(d).__name__}; must be {what} (an object)")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - set(fields))
        if unknown:
            raise _fail(source, unknown[0], d[unknown[0]],
                        f"absent (the keys are {', '.join(fields)})")
        required = [n for n, f in fields.items() if f.default is dataclasses.MISSING
                    and f.default_factory is dataclasses.MISSING]
        missing = [n for n in required if n not in d]
        if missing:
            raise InputError(f"{source}: no {missing[0]!r}; must be {what}")
        data = {"sweep": {k: d[k] for k in ("name", "trainer", "preset", "search", "samples",
                                            "seed", "budget_s", "clock") if k in d},
                "set": d.get("fixed", {}), "env": d.get("env", {}), "space": d.get("space", {}),
                "evaluation": {k: d[k] for k in ("protocol", "k", "select", "curve_every_s",
                                                 "curve_steps", "curve_k", "thresholds")
                               if k in d},
                "resources": {k: d[k] for k in ("cpus_per_trial",) if k in d}}
        spec = parse_spec(data, source, check_configs=False)
        saved = d.get("source", "")
        if not isinstance(saved, str):
            raise _fail(source, "source", saved, "a string (the sweep file's path)")
        return dataclasses.replace(spec, source=saved)


def _fail(source: str, name: str, value: object, allowed: str) -> InputError:
    return InputError(f"{source}: {name} = {value!r}: must be {allowed}")


def _int(source: str, name: str, value: object, lo: int = 0) -> int:
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= lo):
        raise _fail(source, name, value, f"an integer >= {lo}")
    return value


def _number(source: str, name: str, value: object) -> float:
    if not (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value) and value >= 0):
        raise _fail(source, name, value, "a number >= 0")
    return float(value)


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check a sweep file.

    Raises
    ------
    InputError
        For a file that is not TOML, an unknown section or key, or a bad value.
    FileNotFoundError
        If the file does not exist.
    """
    try:
        import tomllib
    except ImportError:                        # Python 3.10: the same parser as a package
        try:
            import tomli as tomllib
        except ImportError:
            raise InputError("sweep file: reading TOML needs Python >= 3.11 (tomllib) or "
                             "the tomli package (pip install tomli)") from None
    path = Path(path)
    src = str(path)
    text = read_text(path, "a sweep file (TOML)")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{src}: not a valid TOML file ({exc})") from None
    return parse_spec(data, src)


def parse_spec(data: dict[str, Any], src: str = "sweep file", check_configs: bool = True
               ) -> SweepSpec:
    """A `SweepSpec` from the TOML's tables (see the module docstring); with
    `check_configs`, every trial's config is built and checked too."""
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise _fail(src, "section", unknown[0], f"one of {', '.join(SECTIONS)}")
    for name in SECTIONS:
        if not isinstance(data.get(name, {}), dict):
            raise _fail(src, name, data[name], "a table")
    sw = dict(data.get("sweep", {}))
    allowed = {"name", "trainer", "preset", "search", "samples", "seed", "budget_s",
               "clock"}
    extra = sorted(set(sw) - allowed)
    if extra:
        raise _fail(src, "sweep." + extra[0], sw[extra[0]], f"one of {', '.join(sorted(allowed))}")
    trainer = sw.get("trainer", "ddpg")
    if trainer not in TRAINERS:
        raise _fail(src, "sweep.trainer", trainer, f"one of {', '.join(TRAINERS)}")
    default_preset = "fast" if trainer == "ddpg" else "paper"
    preset = sw.get("preset", default_preset)
    presets = ("paper", "fast") if trainer == "ddpg" else SB3_ENV_PRESETS
    if preset not in presets:
        raise _fail(src, "sweep.preset", preset, f"one of {', '.join(presets)} for {trainer}")
    search = sw.get("search", "grid")
    if search not in SEARCHES:
        raise _fail(src, "sweep.search", search, " or ".join(SEARCHES))
    samples = _int(src, "sweep.samples", sw.get("samples", 1), 1)
    seed = _int(src, "sweep.seed", sw.get("seed", 0), 0)
    if seed > MAX_SEED:
        raise _fail(src, "sweep.seed", seed, "an integer in [0, 2**63 - 1]")
    budget_s = _number(src, "sweep.budget_s", sw.get("budget_s", 0.0))
    clock = sw.get("clock", "wall")
    if clock not in ("wall", "cpu"):
        raise _fail(src, "sweep.clock", clock, "wall or cpu")
    name = sw.get("name", Path(src).stem)
    if not (isinstance(name, str) and name.strip()):
        raise _fail(src, "sweep.name", name, "a non-empty string")

    space = dict(data.get("space", {}))
    if not space:
        raise _fail(src, "space", space, "a table with at least one searched field")
    for key, value in space.items():
        _check_dimension(src, key, value, search)
    ev = dict(data.get("evaluation", {}))
    keys = ("protocol", "k", "select", "curve_every_s", "curve_steps", "curve_k", "thresholds")
    extra = sorted(set(ev) - set(keys))
    if extra:
        raise _fail(src, "evaluation." + extra[0], ev[extra[0]], "one of " + ", ".join(keys))
    curve_every_s = _number(src, "evaluation.curve_every_s", ev.get("curve_every_s", 0.0))
    curve_steps = ev.get("curve_steps", [])
    if not isinstance(curve_steps, list):
        raise _fail(src, "evaluation.curve_steps", curve_steps, "a list of env-step counts")
    curve_steps = tuple(_int(src, "evaluation.curve_steps", v, 1) for v in curve_steps)
    curve_k = _int(src, "evaluation.curve_k", ev.get("curve_k", 20), 1)
    thresholds = ev.get("thresholds", {})
    if not (isinstance(thresholds, dict) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in thresholds.values())):
        raise _fail(src, "evaluation.thresholds", thresholds,
                    "a table of name = % change of ISO E mean |ẋ_b|")
    if thresholds and not (curve_every_s > 0 or curve_steps):
        raise _fail(src, "evaluation.thresholds", thresholds,
                    "given with curve_every_s > 0 (the times come from the curve)")
    protocol = ev.get("protocol", "paper")
    if protocol not in ("paper", "standard"):
        raise _fail(src, "evaluation.protocol", protocol, "paper or standard")
    from ..evaluation.protocols import MAX_K

    k = _int(src, "evaluation.k", ev.get("k", 10), 1)
    if k > MAX_K:
        raise _fail(src, "evaluation.k", k, f"an integer in 1..{MAX_K}")
    select = ev.get("select", "")
    if not isinstance(select, str):
        raise _fail(src, "evaluation.select", select, "SCENARIO.METRIC, e.g. iso_E.mean_abs_v_b")
    if select:
        _check_select(src, select, protocol)
    res = dict(data.get("resources", {}))
    extra = sorted(set(res) - {"cpus_per_trial"})
    if extra:
        raise _fail(src, "resources." + extra[0], res[extra[0]], "cpus_per_trial")
    cpus = _int(src, "resources.cpus_per_trial", res.get("cpus_per_trial", 1), 1)
    if cpus > MAX_CPUS_PER_TRIAL:
        raise _fail(src, "resources.cpus_per_trial", cpus,
                    f"an integer in 1..{MAX_CPUS_PER_TRIAL}")
    env = dict(data.get("env", {}))
    if env and trainer == "ddpg":
        raise _fail(src, "env", env, "empty for ddpg (set env_id, reward, w_v, w_a, steps "
                                     "in [set] or [space])")
    spec = SweepSpec(name=name.strip(), trainer=trainer, preset=preset, search=search,
                     samples=samples, seed=seed, fixed=dict(data.get("set", {})), env=env,
                     space=space, protocol=protocol, k=k, select=select, cpus_per_trial=cpus,
                     budget_s=budget_s, clock=clock, curve_every_s=curve_every_s,
                     curve_steps=curve_steps,
                     curve_k=curve_k, thresholds={str(n): float(v) for n, v in thresholds.items()},
                     source=src)
    n = trial_count(spec)               # counted before a single trial is built
    if n > MAX_TRIALS:
        raise _fail(src, "space", f"{n:.4g} trials", f"at most {MAX_TRIALS} trials")
    if check_configs:               # every trial's config is checked before anything runs
        try:
            check_params(spec, spec.fixed)
        except InputError as exc:
            raise InputError(f"{src}: [set]: {_without(exc, src)}") from None
        for t in trials(spec):
            try:
                check_params(spec, t["params"])
            except InputError as exc:
                raise InputError(f"{src}: [space] trial {t['key']} ({t['group']}): "
                                 f"{_without(exc, src)}") from None
    return spec


def _without(exc: InputError, src: str) -> str:
    """The message of `exc` without a leading ``"<src>: "``."""
    return str(exc).removeprefix(f"{src}: ")


def _check_select(src: str, select: str, protocol: str) -> None:
    """`InputError` unless `select` is SCENARIO.METRIC of a scenario of `protocol` and a
    metric of the evaluation (a typo would run the whole sweep and pick no best)."""
    from ..evaluation.metrics import METRICS
    from ..evaluation.protocols import scenarios

    names = [sc.name for sc in scenarios(protocol, 1)]
    scenario, _, metric = select.partition(".")
    if scenario not in names:
        raise _fail(src, "evaluation.select", select,
                    f"SCENARIO.METRIC with SCENARIO a {protocol} scenario: {', '.join(names)}")
    if metric not in METRICS:
        raise _fail(src, "evaluation.select", select,
                    f"SCENARIO.METRIC with METRIC one of {', '.join(METRICS)}")


def trial_count(spec: SweepSpec) -> int:
    """How many trials `trials` builds, without building them."""
    if spec.search != "grid":
        return spec.samples
    return math.prod(len(v) for v in spec.space.values())


def _check_dimension(src: str, key: str, value: object, search: str) -> None:
    name = f"space.{key}"
    if isinstance(value, list):
        if not value:
            raise _fail(src, name, value, "a non-empty list of values")
        return
    if search == "random" and isinstance(value, dict) and len(value) == 1:
        (kind, bounds), = value.items()
        ok = (kind in DISTRIBUTIONS and isinstance(bounds, list) and len(bounds) == 2
              and all(isinstance(b, (int, float)) and not isinstance(b, bool)
                      and math.isfinite(b) for b in bounds) and bounds[0] < bounds[1]
              and (kind == "uniform" or bounds[0] > 0))
        if ok:
            return
    allowed = "a list of values" + (
        " or {uniform = [lo, hi]} / {loguniform = [lo, hi]} with lo < hi (lo > 0 for log)"
        if search == "random" else " (grid search)")
    raise _fail(src, name, value, allowed)


def _tupled(value: Any) -> Any:
    return tuple(_tupled(v) for v in value) if isinstance(value, list) else value


def trials(spec: SweepSpec) -> list[dict[str, Any]]:
    """Every trial of the sweep, in a fixed order: {"key", "params", "group"}.

    ``params`` are the fixed fields updated by the trial's point of the space; ``group``
    names the configuration without its seed (trials of one group differ only in seed).
    Random search draws from ``default_rng(spec.seed)``, so the trials are the same each
    time the file is read.
    """
    keys = sorted(spec.space)
    points: list[dict[str, Any]] = []
    if spec.search == "grid":
        for combo in itertools.product(*(spec.space[k] for k in keys)):
            points.append(dict(zip(keys, combo, strict=True)))
    else:
        rng = np.random.default_rng(spec.seed)
        for _ in range(spec.samples):
            point = {}
            for k in keys:
                v = spec.space[k]
                if isinstance(v, list):
                    point[k] = v[int(rng.integers(len(v)))]
                elif "uniform" in v:
                    point[k] = float(rng.uniform(*v["uniform"]))
                else:
                    lo, hi = v["loguniform"]
                    point[k] = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
            points.append(point)
    out = []
    for i, point in enumerate(points):
        params = {**spec.fixed, **point}
        group = {k: v for k, v in point.items() if k != "seed"}
        label = ",".join(f"{k}={group[k]}" for k in sorted(group)) or "default"
        out.append({"key": f"t{i:04d}", "params": params, "group": label})
    return out


def check_params(spec: SweepSpec, params: dict[str, Any]) -> None:
    """Raise `InputError` if a trial's params do not make a valid config of its trainer."""
    if spec.trainer == "ddpg":
        from ..agents.ddpg.presets import check_size, preset

        cfg = {k: _tupled(v) for k, v in params.items()}
        if spec.budget_s > 0:
            cfg["minutes"] = spec.budget_s / 60.0
        check_size(preset(spec.preset, **cfg))
        return
    from ..agents.sb3_options import check_sb3_options
    from ..agents.sb3_trainer import DEFAULTS, sweep_env_overrides
    from ..envs.config import resolve_config

    resolve_config(spec.preset, **sweep_env_overrides({k: _tupled(v) for k, v in spec.env.items()}))
    algo = spec.trainer.split(":", 1)[1]
    try:
        check_sb3_options(algo, {**DEFAULTS[algo], **params})
    except InputError as exc:
        raise InputError(f"{spec.source}: {exc}") from None
