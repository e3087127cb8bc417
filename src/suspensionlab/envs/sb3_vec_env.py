"""Stable-Baselines3 on the native batched env: an SB3 ``VecEnv`` over `SuspensionVectorEnv`.

SB3 does not accept Gymnasium vector envs; wrapping N single envs in its
``DummyVecEnv`` steps them one by one in Python. `SB3VecEnv` gives SB3 the
same transitions from one batched step of the physics::

    from stable_baselines3 import TD3
    from suspensionlab.envs.sb3_vec_env import SB3VecEnv

    env = SB3VecEnv(64, "paper")                  # or SB3VecEnv(SuspensionVectorEnv(...))
    TD3("MlpPolicy", env, seed=0).learn(10_000)

**Semantics** (SB3 2.x ``VecEnv``, exactly ``DummyVecEnv([SuspensionEnv, ...])``;
tests/test_envs_sb3_vec.py compares them step by step):

- ``reset()`` returns the observations only (float32 (n, d)); it uses the
  seeds set by ``seed(s)`` (sub-env i gets s + i, as SB3 gives env i) and the
  options set by ``set_options``, once, then forgets them; the reset infos
  ({"speed": [m/s]}) are in ``reset_infos``.
- ``step_async(actions)`` / ``step_wait()`` return (obs, rewards float32,
  dones, infos); done = terminated or truncated. An ended sub-env is reset
  inside the step (the vector env's SAME_STEP autoreset, from the sub-env's
  own Generator, as DummyVecEnv calls ``env.reset()``): its row of obs is
  the new episode's first observation, ``infos[i]["terminal_observation"]``
  the last one of the ended episode, and ``infos[i]["TimeLimit.truncated"]``
  is True when the episode hit the time limit without a physical failure.
- ``infos[i]`` also holds the single env's step info (every vehicle output,
  and ``termination_reason`` on a termination) unless ``step_info=False``,
  which skips building those N dicts per step (faster at large N; SB3 needs
  only the two keys above).
- ``get_attr`` / ``set_attr`` / ``env_method`` act on the one vector env that
  all sub-envs share (its config is common): ``get_attr`` and
  ``env_method`` return the value once per selected index; ``set_attr`` and
  ``env_method`` need all indices. ``env_is_wrapped`` is False (wrap the
  adapter in SB3's ``VecMonitor`` for episode statistics). No rendering:
  ``render()`` returns None.

SB3 imports torch, so its base class is imported when `SB3VecEnv` is first
used, not with this module (``import suspensionlab.envs`` stays torch-free).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from ..common.validation import InputError, require
from .config import EnvConfig
from .vector_env import SuspensionVectorEnv

INSTALL_HINT = "pip install 'stable-baselines3>=2.3'"
"""How to get SB3 when it is missing."""


def _indices(indices: None | int | Iterable[int], n: int) -> list[int]:
    """SB3's ``VecEnvIndices`` as a list of ints (None = all)."""
    if indices is None:
        return list(range(n))
    if isinstance(indices, (int, np.integer)):
        return [int(indices)]
    return [int(i) for i in indices]


def _value(v: Any) -> Any:
    """One sub-env's info value as the single env gives it: a float or an array."""
    return float(v) if np.ndim(v) == 0 else np.array(v)


class _Adapter:
    """The adapter's behaviour; `SB3VecEnv` adds SB3's ``VecEnv`` as a base class."""

    def __init__(self, env: SuspensionVectorEnv | int = 1, config: EnvConfig | str | None = None,
                 step_info: bool = True, **overrides: Any) -> None:
        if isinstance(env, SuspensionVectorEnv):
            require(config is None and not overrides, "config", config,
                    "None when a SuspensionVectorEnv is given (configure that env)")
            require(env.autoreset_mode is AutoresetMode.SAME_STEP, "autoreset_mode",
                    str(env.autoreset_mode), "SAME_STEP (SB3 resets inside the ending step)")
            venv = env
        else:
            venv = SuspensionVectorEnv(env, config, autoreset_mode=AutoresetMode.SAME_STEP,
                                       **overrides)
        self.venv = venv
        self.step_info = bool(step_info)
        self._actions: np.ndarray | None = None
        super().__init__(venv.num_envs, venv.single_observation_space,   # type: ignore[call-arg]
                         venv.single_action_space)

    # -- SB3 API ---------------------------------------------------------------------------

    def reset(self) -> np.ndarray:
        options = self._vector_options()
        seeds = list(self._seeds)
        obs, info = self.venv.reset(seed=None if all(s is None for s in seeds) else seeds,
                                    options=options)
        speed = info["speed"].tolist()
        self.reset_infos = [{"speed": s} for s in speed]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise RuntimeError("SB3VecEnv.step_wait called without step_async")
        actions, self._actions = self._actions, None
        obs, reward, terminated, truncated, info = self.venv.step(actions)
        dones = terminated | truncated
        n = self.num_envs
        infos: list[dict[str, Any]] = [{} for _ in range(n)]
        if self.step_info:
            self._step_infos(infos, info, dones)
        time_limit = (truncated & ~terminated).tolist()
        for i in range(n):
            infos[i]["TimeLimit.truncated"] = time_limit[i]
        if dones.any():
            final_obs = info["final_obs"]
            speed = info["speed"]
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = final_obs[i]
                self.reset_infos[i] = {"speed": float(speed[i])}
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        if seed is None:     # as SB3: distinct sub-env seeds even when none is given
            seed = int(np.random.SeedSequence().generate_state(1)[0])
        self._seeds = [int(seed) + i for i in range(self.num_envs)]
        return self._seeds

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.venv, attr_name)] * len(_indices(indices, self.num_envs))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        self._require_all(indices, "set_attr")
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs
                   ) -> list[Any]:
        self._require_all(indices, "env_method")
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result] * self.num_envs

    def env_is_wrapped(self, wrapper_class: type, indices=None) -> list[bool]:
        return [False] * len(_indices(indices, self.num_envs))

    def get_images(self) -> list[None]:
        return [None] * self.num_envs

    def render(self, mode: str | None = None) -> None:
        return None

    # -- helpers ---------------------------------------------------------------------------

    def _require_all(self, indices, what: str) -> None:
        chosen = sorted(set(_indices(indices, self.num_envs)))
        require(chosen == list(range(self.num_envs)), f"{what} indices", indices,
                "None or all sub-envs (they share one vector env)")

    def _vector_options(self) -> dict[str, Any] | None:
        """SB3's per-env reset options as the vector env's (a value per sub-env)."""
        opts = [dict(o) if o else {} for o in self._options]
        if not any(opts):
            return None
        keys = set(opts[0])
        if any(set(o) != keys for o in opts):
            raise InputError(f"reset options = {self._options!r}: must have the same keys "
                             "for every sub-env")
        return {k: [o[k] for o in opts] for k in keys}

    def _step_infos(self, infos: list[dict[str, Any]], info: dict[str, Any],
                    dones: np.ndarray) -> None:
        """Each sub-env's step info (for an ended one, of its last step: ``final_info``)."""
        final = info.get("final_info", {})
        for key in self.venv._batch.info_keys:
            values = info[key]
            col = values.tolist() if values.ndim == 1 else [np.array(v) for v in values]
            for i, v in enumerate(col):
                infos[i][key] = v
            if key in final:
                for i in np.flatnonzero(dones):
                    infos[i][key] = _value(final[key][i])
        if "termination_reason" in final:
            mask = final["_termination_reason"]
            for i in np.flatnonzero(mask):
                infos[i]["termination_reason"] = final["termination_reason"][i]


_CLASS: type | None = None


def _sb3_class() -> type:
    """`SB3VecEnv`, built on first use with SB3's ``VecEnv`` as its base (imports torch)."""
    global _CLASS
    if _CLASS is None:
        try:
            from stable_baselines3.common.vec_env import VecEnv
        except ImportError:
            raise InputError(f"stable_baselines3 = not installed: must be installed for "
                             f"SB3VecEnv ({INSTALL_HINT})") from None
        cls = type("SB3VecEnv", (_Adapter, VecEnv), {"__doc__": __doc__,
                                                     "__module__": __name__})
        cls.__abstractmethods__ = frozenset()
        _CLASS = cls
    return _CLASS


def __getattr__(name: str) -> Any:
    if name == "SB3VecEnv":
        cls = _sb3_class()
        globals()[name] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["INSTALL_HINT", "SB3VecEnv"]  # noqa: F822  (SB3VecEnv: built by __getattr__)
