"""Train Stable-Baselines3 TD3 on the seed's env and evaluate it like every other controller.

The registered env ``suspensionlab/QuarterCarPaper-v0`` is a plain Gymnasium
env, so any SB3 agent trains on it; `SB3Policy` wraps the trained model as a
batched `Controller` for `evaluate` and `compare`.

    python examples/train_sb3_td3.py [--quick] [--steps N] [--seed S] [--envs N]

With ``--envs N`` (N > 1) TD3 collects from N cars at once through `SB3VecEnv`, the SB3
VecEnv over the natively batched `SuspensionVectorEnv` (one batched physics call per
step instead of N Python envs).

The default 20 000 steps take a few minutes on 2 CPU cores and give a policy
near skyhook; ``--quick`` (1 000 steps) only shows that the path works.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import TD3
from stable_baselines3.common.noise import NormalActionNoise

import suspensionlab  # noqa: F401  (registers the env ids)
from suspensionlab import SB3Policy, evaluate


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1000 steps, K = 2 evaluation runs")
    ap.add_argument("--steps", type=int, default=None, help="training steps (default 20000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--envs", type=int, default=1,
                    help="cars stepped together through SB3VecEnv (default 1: a plain env)")
    args = ap.parse_args(argv)
    steps = args.steps or (1000 if args.quick else 20_000)
    torch.set_num_threads(1)      # fastest for small networks; 2 threads contend on 2 cores

    # Episodes of 1000 steps of 0.01 s on fresh class-E roads; any EnvConfig field
    # can be overridden here, e.g. max_steps=200 or reward="velocity_acceleration".
    if args.envs > 1:
        from suspensionlab.envs.sb3_vec_env import SB3VecEnv

        env = SB3VecEnv(args.envs, "paper")
    else:
        env = gym.make("suspensionlab/QuarterCarPaper-v0")
    noise = NormalActionNoise(np.zeros(2), 0.3 * np.ones(2))
    model = TD3("MlpPolicy", env, action_noise=noise, learning_starts=500, seed=args.seed,
                policy_kwargs={"net_arch": [64, 64]}, device="cpu", verbose=0)
    model.learn(total_timesteps=steps)

    controller = SB3Policy(model, observation="paper", name="sb3-td3")
    result = evaluate(controller, protocol="paper", k=2 if args.quick else 50)
    for r in result.results:
        print(f"{r.scenario.label:<12} {r.change['mean_abs_v_b']:+7.2f} % mean |ẋ_b|"
              f"  {r.change['mean_abs_a_b']:+7.2f} % mean |ẍ_b|  vs passive")


if __name__ == "__main__":
    main()
