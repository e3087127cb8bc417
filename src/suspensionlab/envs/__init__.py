"""Gymnasium environments for active suspension: a single env and a natively batched vector env.

Importing this package registers ``suspensionlab/QuarterCar-v0`` (ISO 8608
roads, 20 m/s) and ``suspensionlab/QuarterCarPaper-v0`` (the seed's set-up);
`gymnasium.make_vec` on either id returns a `QuarterCarVectorEnv`.
"""

from .config import ISO_ENV, PAPER_ENV, PRESETS, EnvConfig, resolve_config
from .quarter_car_env import QuarterCarEnv
from .registration import ENV_IDS, register_envs
from .rewards import (
    REWARDS,
    RewardConfig,
    StepOutputs,
    WkFilter,
    acceleration_reward,
    comfort_reward,
    compute_reward,
    paper_reward,
    velocity_acceleration_reward,
)
from .vector_env import QuarterCarVectorEnv

register_envs()

__all__ = [
    "ENV_IDS",
    "ISO_ENV",
    "PAPER_ENV",
    "PRESETS",
    "REWARDS",
    "EnvConfig",
    "QuarterCarEnv",
    "QuarterCarVectorEnv",
    "RewardConfig",
    "StepOutputs",
    "WkFilter",
    "acceleration_reward",
    "comfort_reward",
    "compute_reward",
    "paper_reward",
    "register_envs",
    "resolve_config",
    "velocity_acceleration_reward",
]
