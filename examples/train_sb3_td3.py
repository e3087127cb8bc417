"""Train Stable-Baselines3 TD3 on the seed's env and evaluate it like every other controller.

The registered env ``suspensionlab/QuarterCarPaper-v0`` is a plain Gymnasium
env, so any SB3 agent trains on it; `SB3Policy` wraps the trained model as a
batched `Controller` for `evaluate` and `compare`.

    python examples/train_sb3_td3.py [--quick] [--total-steps N] [--seed S] [--envs N]

With ``--envs N`` (N > 1) TD3 collects from N cars at once through `SB3VecEnv`, the SB3
VecEnv over the natively batched `SuspensionVectorEnv` (one batched physics call per
step instead of N Python envs).

The default 20 000 steps take a few minutes on 2 CPU cores and give a policy
near skyhook; ``--quick`` (1 000 steps) only shows that the path works.
"""

from __future__ import annotations

import argparse


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1000 steps in all, K = 2 evaluation runs")
    ap.add_argument("--total-steps", "--steps", dest="steps", type=int, default=None,
                    help="env steps of the whole training, not per episode (default 20000; "
                         "episodes are 1000 steps)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--envs", type=int, default=1,
                    help="cars stepped together through SB3VecEnv (default 1: a plain env)")
    args = ap.parse_args(argv)
    steps = args.steps or (1000 if args.quick else 20_000)
    print(f"training Stable-Baselines3 TD3 for {steps:,} steps on the seed's env "
          f"({args.envs} car{'s' if args.envs > 1 else ''} at a time; progress on stderr)",
          flush=True)

    # Imported after that first line: torch and SB3 take seconds to load.
    import gymnasium as gym
    import numpy as np
    import torch
    from stable_baselines3 import TD3
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise
    from tqdm import tqdm

    import suspensionlab  # noqa: F401  (registers the env ids)
    from suspensionlab import SB3Policy, evaluate

    class Progress(BaseCallback):
        """A bar on stderr over the training steps, with the time left."""

        def _on_training_start(self) -> None:
            self.bar = tqdm(total=steps, desc="TD3", unit="step", smoothing=0.1)

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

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
    model.learn(total_timesteps=steps, callback=Progress())

    controller = SB3Policy(model, observation="paper", name="sb3-td3")
    k = 2 if args.quick else 50
    print(f"evaluating it on the paper protocol, K = {k} roads per scenario", flush=True)
    result = evaluate(controller, protocol="paper", k=k, progress=True)
    for r in result.results:
        print(f"{r.scenario.label:<12} {r.change['mean_abs_v_b']:+7.2f} % mean |ẋ_b|"
              f"  {r.change['mean_abs_a_b']:+7.2f} % mean |ẍ_b|  vs passive")


if __name__ == "__main__":
    main()
