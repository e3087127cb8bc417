"""`SuspensionVectorEnv`: N vehicles (quarter, half or full cars) stepped as one batch, with
Gymnasium 1.x autoreset.

`QuarterCarVectorEnv`, its name before the half and full car, is the same class under a
deprecated name (`suspensionlab.envs`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..common.validation import require
from ..roads.profile import RoadProfile
from ..roads.two_track import TwoTrackRoad
from .config import EnvConfig, resolve_config
from .core import EnvBatch
from .suspension_env import check_options, check_speed, spaces


def _np_random(seed: int | None) -> np.random.Generator:
    """gymnasium's ``seeding.np_random(seed)[0]`` (PCG64 of ``SeedSequence(seed)``; the same
    Generator), built directly for an int seed: half the time for 4096 envs."""
    if seed is None or not isinstance(seed, int) or seed < 0:
        return seeding.np_random(seed)[0]             # its checks and errors
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))


def _put(info: dict[str, Any], key: str, values: Any, mask: np.ndarray) -> None:
    """Gymnasium's vector info layout: values per env and the mask ``_key`` of valid ones."""
    info[key] = values
    info[f"_{key}"] = mask


class SuspensionVectorEnv(VectorEnv):
    """`SuspensionEnv` × num_envs, stepped in one batched call of the vehicle's physics.

    Sub-env i behaves exactly as a `SuspensionEnv` with the same config
    reset with seed s + i when the vector env is reset with seed s (or with
    seed[i] for a list): each sub-env has its own Generator, seeded as
    Gymnasium seeds ``Env.np_random``, so the roads, speeds and every step
    match the single env's (tests/test_envs_vector.py). The random roads
    (``iso:*``, ``iso2:*``, ``paper:*``) of all resetting sub-envs are generated
    together, the same roads as one by one (`episode_roads`), and kept on their
    grids, sampled for the integrator a block of steps at a time (`envs.core`).

    Parameters
    ----------
    num_envs : int
    config : EnvConfig or str or None
        An `EnvConfig` or a preset name ("iso", "paper", "half", "full"); "iso" if None.
    autoreset_mode : AutoresetMode or str
        NEXT_STEP (default): the step after an episode's end resets that
        sub-env, ignores its action and returns its first observation with
        reward 0. SAME_STEP: the ending step already returns the new episode's
        first observation, the final one in ``info["final_obs"]`` (object
        array, ``info["_final_obs"]`` marks the ended sub-envs) and its step
        info in ``info["final_info"]``. DISABLED: reset ended sub-envs with
        ``reset(options={"reset_mask": mask})``.
    render_mode : None
    **overrides
        `EnvConfig` fields.

    Notes
    -----
    Info follows Gymnasium's vector layout: ``info[key]`` is an array over
    sub-envs and ``info["_" + key]`` marks the sub-envs for which it holds.
    Reset options: ``reset_mask`` (bool (num_envs,)), ``road`` (a RoadProfile
    for all resetting sub-envs or a sequence of num_envs) and ``speed`` (a
    number or a sequence of num_envs) [m/s].
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, config: EnvConfig | str | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, **overrides: Any) -> None:
        require(isinstance(num_envs, (int, np.integer)) and not isinstance(num_envs, bool)
                and num_envs >= 1, "num_envs",
                num_envs, "an integer >= 1")
        require(render_mode is None, "render_mode", render_mode, "None (no rendering)")
        self.config = resolve_config(config, **overrides)
        self.num_envs = int(num_envs)
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = None
        self.single_observation_space, self.single_action_space = spaces(self.config)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._batch = EnvBatch(self.config, self.num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        road, speed = check_options(options, ("road", "speed", "reset_mask"))
        mask = (options or {}).get("reset_mask")
        if mask is None:
            mask = np.ones(n, dtype=bool)
        require(isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (n,)
                and mask.any(), "options['reset_mask']", mask,
                f"a bool ndarray of shape ({n},) with at least one True")
        require(self._started or mask.all(), "options['reset_mask']", mask,
                "all True on the first reset")
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(n)]
        else:
            seeds = [None if s is None else int(s) for s in seed]
            require(len(seeds) == n, "seed", seed, f"an int or a sequence of {n} seeds")
        idx = np.flatnonzero(mask)
        for i in idx:
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i] = _np_random(seeds[i])
        obs, info = self._reset_envs(idx, self._per_env(road, "road", idx),
                                     self._per_env(speed, "speed", idx))
        self._started = True
        if idx.size < n:
            obs = self._batch.observe()
        return obs, info

    def step(self, actions: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._started:
            raise RuntimeError(f"{type(self).__name__}.step called before reset")
        n, mode = self.num_envs, self.autoreset_mode
        pending = self._ended.copy()
        if mode is AutoresetMode.DISABLED and pending.any():
            raise RuntimeError(f"sub-envs {np.flatnonzero(pending).tolist()} have ended: reset "
                               "them with reset(options={'reset_mask': mask}) first")
        zeros = np.zeros(n, dtype=bool)
        if mode is AutoresetMode.NEXT_STEP and pending.all():
            obs, info = self._reset_envs(np.arange(n))
            self._ended = zeros
            return obs, np.zeros(n), zeros, zeros.copy(), info

        obs, reward, terminated, truncated, step_info, reasons = self._batch.step(actions)
        info: dict[str, Any] = {}
        if mode is AutoresetMode.NEXT_STEP:
            if pending.any():
                idx = np.flatnonzero(pending)
                obs[idx], reset_info = self._reset_envs(idx)
                reward[idx] = 0.0
                terminated[idx] = truncated[idx] = False
                info.update(reset_info)
            self._add_step_info(info, step_info, reasons, terminated, ~pending)
            self._ended = terminated | truncated
            return obs, reward, terminated, truncated, info

        ended = terminated | truncated
        if mode is AutoresetMode.SAME_STEP and ended.any():
            idx = np.flatnonzero(ended)
            final_obs = np.full(n, None, dtype=object)
            for i in idx:
                final_obs[i] = obs[i].copy()
            final_info: dict[str, Any] = {}
            self._add_step_info(final_info, step_info, reasons, terminated, ended)
            _put(info, "final_obs", final_obs, ended)
            _put(info, "final_info", final_info, ended.copy())
            obs[idx], reset_info = self._reset_envs(idx)
            info.update(reset_info)
            self._add_step_info(info, step_info, None, terminated, ~ended)
        else:
            self._add_step_info(info, step_info, reasons, terminated, np.ones(n, dtype=bool))
            if mode is AutoresetMode.DISABLED:
                self._ended = ended
        return obs, reward, terminated, truncated, info

    def _reset_envs(self, idx: np.ndarray, roads: list | None = None, speeds: list | None = None
                    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset sub-envs idx with their own Generators; their observations and reset info."""
        obs, reset_info = self._batch.reset(idx, [self._rngs[i] for i in idx], roads, speeds)
        self._ended[idx] = False
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[idx] = True
        info: dict[str, Any] = {}
        for key, values in reset_info.items():      # "speed", and a spread's parameters
            full = np.zeros(self.num_envs)
            full[idx] = values
            _put(info, key, full, mask)
        return obs, info

    def _add_step_info(self, info: dict[str, Any], step_info: dict[str, np.ndarray],
                       reasons: np.ndarray | None, terminated: np.ndarray, mask: np.ndarray
                       ) -> None:
        """Step info of the sub-envs in `mask` (values elsewhere zeroed)."""
        full = bool(mask.all())
        for key in self._batch.info_keys:
            v = step_info[key]
            values = v if full else np.where(mask.reshape((-1,) + (1,) * (v.ndim - 1)), v, 0.0)
            _put(info, key, values, mask.copy())
        if reasons is not None and (terminated & mask).any():
            _put(info, "termination_reason", np.where(mask, reasons, ""), terminated & mask)

    def _per_env(self, value: Any, name: str, idx: np.ndarray) -> list | None:
        """A reset option (one value for all, or one per sub-env) for the sub-envs idx."""
        if value is None:
            return None
        roads = (RoadProfile, TwoTrackRoad)
        single = isinstance(value, roads) if name == "road" else np.ndim(value) == 0
        if single:
            values = [value] * self.num_envs
        else:
            values = list(value)
            require(len(values) == self.num_envs, f"options[{name!r}]", f"{len(values)} values",
                    f"one value or a sequence of {self.num_envs}")
        if name == "road":
            for v in values:
                require(isinstance(v, roads), "options['road']", type(v).__name__,
                        "a RoadProfile (or TwoTrackRoad) or a sequence of them")
            return [values[i] for i in idx]
        return [check_speed(values[i]) for i in idx]
