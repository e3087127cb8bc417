"""Stable-Baselines3 algorithms (TD3, SAC, PPO, DDPG) on the batched env, with resume.

A run trains ``SB3VecEnv(n_envs, env config)`` for ``timesteps`` env steps in chunks of
``chunk`` steps; after each chunk the model's parameters (policy and optimizer state
dicts, `get_parameters`) go to ``RUN/sb3_params.pt`` and the counters to
``RUN/sb3_state.json``, replaced as one pair (`common.fileset`: after a kill, the old
pair or the new one, never one chunk's parameters beside another's counters), so a killed
run resumes from the last chunk
(the weights load with ``weights_only=True``: no pickled objects). A resumed off-policy
run starts with an empty replay buffer and fresh exploration noise: it continues, it is
not bit-identical to the uninterrupted run.
"""

from __future__ import annotations

import copy
import io
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ..common import fileset
from ..common.validation import InputError
from ..controllers.sb3 import SB3Policy
from .sb3_options import check_sb3_options

ALGOS = ("td3", "sac", "ppo", "ddpg")
"""SB3 algorithms a run can use."""
PARAMS_FILE = "sb3_params.pt"
STATE_FILE = "sb3_state.json"
CHECKPOINT_TAG = "sb3.checkpoint"
"""The `common.fileset` tag of the parameters and state pair (replaced as a whole)."""
DEFAULTS: dict[str, dict[str, Any]] = {
    "td3": {"learning_starts": 1000, "batch_size": 256, "policy_kwargs": {"net_arch": [64, 64]}},
    "sac": {"learning_starts": 1000, "batch_size": 256, "policy_kwargs": {"net_arch": [64, 64]}},
    "ddpg": {"learning_starts": 1000, "batch_size": 256, "policy_kwargs": {"net_arch": [64, 64]}},
    "ppo": {"n_steps": 256, "batch_size": 256, "policy_kwargs": {"net_arch": [64, 64]}},
}
"""Small-network defaults in the spirit of the RL zoo's for continuous control; any keyword
of the algorithm overrides them."""


class _ScaledModel:
    """``predict`` of an SB3 policy on observations multiplied by a fixed scale."""

    def __init__(self, policy: Any, scale: np.ndarray | None) -> None:
        self.policy, self.scale = policy, scale

    def predict(self, obs, deterministic: bool = True):
        obs = np.asarray(obs, dtype=np.float32)
        if self.scale is not None:
            obs = obs * self.scale
        if isinstance(self.policy, torch.nn.Module):
            # an SB3 policy on a [-1, 1] Box: its `_predict` is `predict` without the numpy
            # round trips and checks (≈ 1 ms a call); actions clipped as `predict` does
            self.policy.set_training_mode(False)
            with torch.no_grad():
                a = self.policy._predict(torch.from_numpy(obs), deterministic=deterministic)
            return np.clip(a.numpy(), -1.0, 1.0), None
        return self.policy.predict(obs, deterministic=deterministic)


def _scaled_env(env: Any, scale: np.ndarray):
    """`env` with its observations (and infos' ``terminal_observation``) times `scale`."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class ScaledObservations(VecEnvWrapper):
        def reset(self):
            return self.venv.reset() * scale

        def step_wait(self):
            obs, rewards, dones, infos = self.venv.step_wait()
            for info in infos:
                if "terminal_observation" in info:
                    info["terminal_observation"] = info["terminal_observation"] * scale
            return obs * scale, rewards, dones, infos

    return ScaledObservations(env)


def _reward(value: Any):
    """An env ``reward`` override from a sweep file: a name or a table of RewardConfig fields."""
    from ..rollout.rewards import RewardConfig

    if isinstance(value, str):
        return RewardConfig(name=value)
    if isinstance(value, dict):
        try:
            return RewardConfig(**value)
        except TypeError as exc:
            raise InputError(f"reward = {value!r}: must be RewardConfig fields ({exc})"
                             ) from None
    return value


def sweep_env_overrides(overrides: dict[str, Any] | None) -> dict[str, Any]:
    """EnvConfig overrides with ``reward`` given as a name or a table made a RewardConfig."""
    out = dict(overrides or {})
    if "reward" in out:
        out["reward"] = _reward(out["reward"])
    return out


def _algo_class(algo: str):
    try:
        import stable_baselines3 as sb3
    except ImportError:
        raise InputError("stable_baselines3 = not installed: must be installed for the sb3 "
                         "trainers (pip install 'stable-baselines3>=2.3')") from None
    if algo not in ALGOS:
        raise InputError(f"algorithm = {algo!r}: must be one of {', '.join(ALGOS)}")
    return getattr(sb3, algo.upper())


def train_sb3(algo: str, run_dir: str | Path, env_preset: str = "paper",
              env_overrides: dict[str, Any] | None = None, timesteps: int = 10_000,
              n_envs: int = 4, seed: int = 0, chunk: int = 5_000, torch_threads: int = 1,
              seconds: float | None = None, obs_scale: tuple[float, ...] | None = None,
              noise_sigma: float | None = None, clock: str = "wall",
              on_step: Callable[[int, float, Callable[[], Any]], None] | None = None,
              **kwargs: Any) -> dict[str, Any]:
    """Train (or resume) one SB3 run in `run_dir`; returns {"policy", "wall_s", "timesteps",
    "cpu_s", "stopped_by"}.

    Parameters
    ----------
    algo : {"td3", "sac", "ppo", "ddpg"}
    run_dir : path
        Checkpoints go here; an existing checkpoint is resumed.
    env_preset, env_overrides
        The env (`envs.config.resolve_config`).
    timesteps : int
        Env steps in total (over all sub-envs).
    n_envs : int
        Sub-envs of the batched env.
    seed : int
    chunk : int
        Env steps between checkpoints.
    torch_threads : int
    seconds : float, optional
        Training wall-clock budget [s] (over resumes); None: `timesteps` only.
    obs_scale : tuple of float, optional
        Per-component factor on the observations (length = the observation's size).
    noise_sigma : float, optional
        Gaussian exploration noise of TD3 / DDPG (std of each action in [−1, 1]), drawn
        independently per sub-env (SB3's `VectorizedActionNoise`).
    clock : {"wall", "cpu"}
        What `seconds` and `on_step`'s time count: wall-clock, or this process's CPU time
        (one thread: the wall-clock of a dedicated core).
    on_step : callable, optional
        ``on_step(timesteps, seconds_so_far, policy)`` after every vector step.
    **kwargs
        Keyword arguments of the algorithm (over `DEFAULTS`), checked by
        `sb3_options.check_sb3_options` (e.g. SAC's ``ent_coef = "auto_0.01"``: tuned,
        starting at 0.01; PPO's ``normalize_advantage``, ``use_sde``; ``policy_kwargs``
        with ``net_arch`` and ``log_std_init``).

    Raises
    ------
    InputError
        For a keyword the algorithm does not take or a bad value.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    from ..envs.sb3_vec_env import SB3VecEnv

    cls = _algo_class(algo)
    if clock not in ("wall", "cpu"):
        raise InputError(f"clock = {clock!r}: must be wall or cpu")
    tick = time.process_time if clock == "cpu" else time.perf_counter
    own = {"timesteps": timesteps, "n_envs": n_envs, "seed": seed, "chunk": chunk,
           "torch_threads": torch_threads, "seconds": seconds, "obs_scale": obs_scale,
           "noise_sigma": noise_sigma}
    check_sb3_options(algo, {**DEFAULTS[algo], **kwargs,
                             **{k: v for k, v in own.items() if v is not None}})
    torch.set_num_threads(int(torch_threads))
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    venv = SB3VecEnv(int(n_envs), env_preset, step_info=False, **sweep_env_overrides(env_overrides))
    scale = None
    if obs_scale is not None:
        scale = np.asarray(obs_scale, dtype=np.float32).ravel()
        if scale.shape != venv.observation_space.shape or not np.all(np.isfinite(scale)):
            raise InputError(f"obs_scale = {list(obs_scale)!r}: must be "
                             f"{venv.observation_space.shape[0]} finite numbers")
    env = venv if scale is None else _scaled_env(venv, scale)
    options = {**DEFAULTS[algo], **kwargs}
    if noise_sigma is not None:
        from stable_baselines3.common.noise import NormalActionNoise, VectorizedActionNoise

        options["action_noise"] = VectorizedActionNoise(
            NormalActionNoise(np.zeros(venv.action_space.shape),
                              float(noise_sigma) * np.ones(venv.action_space.shape)), int(n_envs))
    try:
        model = cls("MlpPolicy", env, seed=int(seed), device="cpu", verbose=0, **options)
    except TypeError as exc:
        raise InputError(f"{algo} arguments = {sorted(kwargs)}: {exc}") from None
    done, wall, cpu = 0, 0.0, 0.0
    state_path, params_path = run_dir / STATE_FILE, run_dir / PARAMS_FILE
    fileset.recover(run_dir, CHECKPOINT_TAG, follow=(PARAMS_FILE, STATE_FILE))
    if state_path.is_file() and params_path.is_file():
        state = json.loads(state_path.read_text())
        params = torch.load(params_path, weights_only=True)
        model.set_parameters(params, exact_match=True)
        done, wall = int(state["timesteps"]), float(state["wall_s"])
        cpu = float(state.get("cpu_s", 0.0))
    observation = venv.venv.config.observation

    def frozen():
        return SB3Policy(_ScaledModel(copy.deepcopy(model.policy), scale), observation,
                         name=f"sb3-{algo}")

    mark = {"t0": 0.0, "c0": 0.0, "steps0": 0}

    def spent() -> float:
        return cpu if clock == "cpu" else wall

    class Budget(BaseCallback):
        def _on_step(self) -> bool:
            now = spent() + tick() - mark["t"]
            steps = done + self.model.num_timesteps - mark["steps0"]
            if on_step is not None:
                on_step(steps, now, frozen)
            return seconds is None or now < seconds

    stopped_by = "timesteps"
    while done < timesteps:
        if seconds is not None and spent() >= seconds:
            stopped_by = "seconds"
            break
        mark.update(t0=time.perf_counter(), c0=time.process_time(), t=tick(),
                    steps0=model.num_timesteps)
        step = min(chunk, timesteps - done)
        model.learn(total_timesteps=step, reset_num_timesteps=False, callback=Budget())
        done += model.num_timesteps - mark["steps0"]
        wall += time.perf_counter() - mark["t0"]
        cpu += time.process_time() - mark["c0"]
        buf = io.BytesIO()
        torch.save(model.get_parameters(), buf)
        fileset.replace_files(run_dir, CHECKPOINT_TAG, {   # the pair as a whole, state last
            PARAMS_FILE: buf.getvalue(),
            STATE_FILE: json.dumps({"algo": algo, "timesteps": done, "wall_s": wall,
                                    "cpu_s": cpu}).encode()})
    if seconds is not None and spent() >= seconds:
        stopped_by = "seconds"
    return {"policy": SB3Policy(_ScaledModel(model, scale), observation, name=f"sb3-{algo}"),
            "wall_s": wall, "cpu_s": cpu, "timesteps": done, "stopped_by": stopped_by}
