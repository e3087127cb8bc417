"""Stable-Baselines3 on the registered paper env: a smoke test of the integration.

2000 TD3 steps are far too few to learn a suspension law; this checks that SB3's
TD3 collects, trains and evaluates on our env without error, not that it learns
(the algorithm comparison with real budgets is a benchmark).
"""

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")


def test_td3_smoke_2000_steps_train_and_evaluate():
    import gymnasium as gym
    from stable_baselines3 import TD3
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    import suspensionlab.envs  # noqa: F401  (registers the ids)

    env = gym.make("suspensionlab/QuarterCarPaper-v0")
    torch.set_num_threads(1)
    model = TD3("MlpPolicy", env, learning_starts=200, train_freq=(8, "step"), gradient_steps=1,
                batch_size=64, policy_kwargs={"net_arch": [16, 16]}, seed=0, device="cpu")
    model.learn(total_timesteps=2000)
    assert model.num_timesteps == 2000 and model.replay_buffer.size() == 2000
    eval_env = Monitor(gym.make("suspensionlab/QuarterCarPaper-v0", max_steps=200))
    eval_env.reset(seed=1)                # evaluate_policy resets without a seed: these roads
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=2)
    # 200 steps of −0.1·|ẋ_b|: finite and negative, a bounded body velocity (< 1 m/s).
    assert np.isfinite(mean) and -20.0 < mean < 0.0 and np.isfinite(std)
