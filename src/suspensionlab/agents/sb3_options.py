"""The keyword arguments an SB3 run takes from a sweep file or a caller, checked.

`check_sb3_options(algo, options)` raises `InputError` (field, value, what is allowed) for
a keyword the algorithm does not take or a bad value, before any model is built: a sweep
file is checked when it is read, not when its trial fails on Ray. The keywords are
Stable-Baselines3 2.x's (``TD3``, ``SAC``, ``PPO``, ``DDPG``) that a TOML file can hold,
and the run's own (`TRAINER_KEYS`). No SB3 import: the check runs without it installed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from ..common.limits import require_seed, require_threads
from ..common.validation import InputError

Check = Callable[[str, Any], None]


def _fail(name: str, value: Any, allowed: str) -> InputError:
    return InputError(f"{name} = {value!r}: must be {allowed}")


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def _int(lo: int) -> Check:
    def check(name: str, value: Any) -> None:
        if not (_is_int(value) and value >= lo):
            raise _fail(name, value, f"an integer >= {lo}")
    return check


def _seed(name: str, value: Any) -> None:
    require_seed(value, name)


def _threads(name: str, value: Any) -> None:
    require_threads(value, name)


def _number(lo: float, hi: float = math.inf, open_lo: bool = False) -> Check:
    def check(name: str, value: Any) -> None:
        ok = _is_number(value) and (value > lo if open_lo else value >= lo) and value <= hi
        if not ok:
            bound = f"> {lo:g}" if open_lo else f">= {lo:g}"
            raise _fail(name, value, f"a number {bound}" + (f" and <= {hi:g}"
                                                           if math.isfinite(hi) else ""))
    return check


def _bool(name: str, value: Any) -> None:
    if not isinstance(value, bool):
        raise _fail(name, value, "true or false")


def _train_freq(name: str, value: Any) -> None:
    if _is_int(value) and value >= 1:
        return
    if (isinstance(value, (list, tuple)) and len(value) == 2 and _is_int(value[0])
            and value[0] >= 1 and value[1] in ("step", "episode")):
        return
    raise _fail(name, value, 'an integer >= 1 or [n >= 1, "step" or "episode"]')


def _gradient_steps(name: str, value: Any) -> None:
    if not (_is_int(value) and (value >= 1 or value == -1)):
        raise _fail(name, value, "an integer >= 1, or -1 (as many as env steps collected)")


def _sac_ent_coef(name: str, value: Any) -> None:
    """SAC's entropy coefficient: a number > 0, "auto" (tuned, from 1) or "auto_X" (tuned,
    from X > 0)."""
    if _is_number(value) and value > 0 or value == "auto":
        return
    if isinstance(value, str) and value.startswith("auto_"):
        try:
            start = float(value[5:])
        except ValueError:
            start = math.nan
        if math.isfinite(start) and start > 0:
            return
    raise _fail(name, value, 'a number > 0, "auto" or "auto_X" with X > 0 (tuned from X)')


def _target_entropy(name: str, value: Any) -> None:
    if not (value == "auto" or _is_number(value)):
        raise _fail(name, value, '"auto" (−action dimension) or a number')


def _net_arch(name: str, value: Any) -> None:
    def layers(v: Any) -> bool:
        return isinstance(v, (list, tuple)) and all(_is_int(n) and n >= 1 for n in v)

    if layers(value):
        return
    if (isinstance(value, dict) and value and set(value) <= {"pi", "vf", "qf"}
            and all(layers(v) for v in value.values())):
        return
    raise _fail(name, value, "a list of layer sizes >= 1, or a table of them by pi, vf, qf")


def _policy_kwargs(name: str, value: Any) -> None:
    if not isinstance(value, dict):
        raise _fail(name, value, "a table (net_arch, log_std_init, ...)")
    checks: dict[str, Check] = {"net_arch": _net_arch, "log_std_init": _number(-math.inf),
                                "n_critics": _int(1), "squash_output": _bool,
                                "full_std": _bool, "use_expln": _bool,
                                "share_features_extractor": _bool, "ortho_init": _bool,
                                "clip_mean": _number(0.0, open_lo=True)}
    for key, v in value.items():
        if key not in checks:
            raise _fail(f"{name}.{key}", v, "one of " + ", ".join(sorted(checks)))
        checks[key](f"{name}.{key}", v)


def _obs_scale(name: str, value: Any) -> None:
    if not (isinstance(value, (list, tuple)) and value and all(_is_number(v) for v in value)):
        raise _fail(name, value, "a list of finite numbers (one per observation component)")


_COMMON: dict[str, Check] = {
    "learning_rate": _number(0.0, open_lo=True), "gamma": _number(0.0, 1.0),
    "batch_size": _int(1), "policy_kwargs": _policy_kwargs}
_OFF_POLICY: dict[str, Check] = {
    **_COMMON, "buffer_size": _int(1), "learning_starts": _int(0), "tau": _number(0.0, 1.0),
    "train_freq": _train_freq, "gradient_steps": _gradient_steps, "n_steps": _int(1),
    "optimize_memory_usage": _bool}
_SDE: dict[str, Check] = {"use_sde": _bool, "sde_sample_freq": _int(-1)}
ALGO_KEYS: dict[str, dict[str, Check]] = {
    "td3": {**_OFF_POLICY, "policy_delay": _int(1), "target_policy_noise": _number(0.0),
            "target_noise_clip": _number(0.0)},
    "ddpg": dict(_OFF_POLICY),
    "sac": {**_OFF_POLICY, **_SDE, "ent_coef": _sac_ent_coef, "target_entropy": _target_entropy,
            "target_update_interval": _int(1), "use_sde_at_warmup": _bool},
    "ppo": {**_COMMON, **_SDE, "n_steps": _int(1), "n_epochs": _int(1),
            "gae_lambda": _number(0.0, 1.0), "clip_range": _number(0.0, open_lo=True),
            "clip_range_vf": _number(0.0, open_lo=True), "normalize_advantage": _bool,
            "ent_coef": _number(0.0), "vf_coef": _number(0.0),
            "max_grad_norm": _number(0.0, open_lo=True), "target_kl": _number(0.0, open_lo=True)},
}
"""Per algorithm: the SB3 keywords a run takes, each with its check."""
TRAINER_KEYS: dict[str, Check] = {
    "timesteps": _int(1), "n_envs": _int(1), "seed": _seed, "chunk": _int(1),
    "torch_threads": _threads, "seconds": _number(0.0, open_lo=True), "obs_scale": _obs_scale,
    "noise_sigma": _number(0.0, open_lo=True)}
"""The run's own keywords (`train_sb3`), beside the algorithm's."""
NOISE_ALGOS = ("td3", "ddpg", "sac")
"""Algorithms that take ``noise_sigma`` (an SB3 action noise)."""


def check_sb3_options(algo: str, options: dict[str, Any]) -> None:
    """Raise `InputError` unless every entry of `options` is a keyword of `algo` (or of the
    run, `TRAINER_KEYS`) with an allowed value.

    Parameters
    ----------
    algo : {"td3", "sac", "ppo", "ddpg"}
    options : dict
        Keyword -> value, as a sweep file's [set] and [space] give them.
    """
    if algo not in ALGO_KEYS:
        raise _fail("algorithm", algo, "one of " + ", ".join(ALGO_KEYS))
    checks = {**ALGO_KEYS[algo], **TRAINER_KEYS}
    if algo not in NOISE_ALGOS:
        checks.pop("noise_sigma")
    for key, value in options.items():
        if key not in checks:
            raise _fail(key, value, f"a keyword of {algo}: one of {', '.join(sorted(checks))}")
        checks[key](key, value)
    if algo == "ppo":
        n_steps = options.get("n_steps", 2048) * options.get("n_envs", 1)
        if n_steps < 2:
            raise _fail("n_steps × n_envs", n_steps, "> 1 (a rollout of 2 steps or more)")
        if options.get("batch_size", 64) < 2:
            raise _fail("batch_size", options["batch_size"], ">= 2 for ppo")
