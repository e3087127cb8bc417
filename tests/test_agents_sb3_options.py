"""The SB3 keywords of a run or sweep file: bad ones are refused when the file is read, and
what the check lets through is what Stable-Baselines3 builds a model from."""

import math

import pytest

from suspensionlab.agents.sb3_options import ALGO_KEYS, check_sb3_options
from suspensionlab.common.validation import InputError
from suspensionlab.sweep.spec import parse_spec


@pytest.mark.parametrize("algo, options, match", [
    ("sac", {"ent_coef": "auto_"}, "ent_coef = 'auto_': must be a number > 0, \"auto\""),
    ("sac", {"ent_coef": "auto_-0.1"}, "ent_coef"),
    ("sac", {"ent_coef": 0.0}, "ent_coef"),
    ("sac", {"learning_starts": -1}, "learning_starts = -1: must be an integer >= 0"),
    ("sac", {"learning_starts": 1.5}, "learning_starts"),
    ("sac", {"train_freq": [4, "steps"]}, "train_freq"),
    ("sac", {"gradient_steps": 0}, "gradient_steps = 0"),
    ("sac", {"use_sde": 1}, "use_sde = 1: must be true or false"),
    ("td3", {"use_sde": True}, "use_sde = True: must be a keyword of td3"),
    ("ppo", {"noise_sigma": 0.1}, "noise_sigma = 0.1: must be a keyword of ppo"),
    ("ppo", {"n_steps": 1, "n_envs": 1}, "n_steps × n_envs = 1"),
    ("ppo", {"n_epochs": 0}, "n_epochs"),
    ("ppo", {"ent_coef": "auto"}, "ent_coef = 'auto': must be a number >= 0"),
    ("ppo", {"gae_lambda": 1.5}, "gae_lambda = 1.5: must be a number >= 0 and <= 1"),
    ("ppo", {"normalize_advantage": "yes"}, "normalize_advantage"),
    ("ppo", {"learning_rate": 0.0}, "learning_rate = 0.0: must be a number > 0"),
    ("ppo", {"policy_kwargs": {"log_std_init": math.nan}}, "policy_kwargs.log_std_init"),
    ("ppo", {"policy_kwargs": {"net_arch": [64, 0]}}, "policy_kwargs.net_arch"),
    ("ppo", {"policy_kwargs": {"activation": "tanh"}}, "policy_kwargs.activation"),
    ("ddpg", {"tau": 2.0}, "tau = 2.0"),
    ("ddpg", {"noise_sigma": -0.1}, "noise_sigma = -0.1: must be a number > 0"),
    ("ddpg", {"obs_scale": []}, "obs_scale"),
])
def test_bad_keywords_and_values_name_the_field(algo, options, match):
    with pytest.raises(InputError, match=match):
        check_sb3_options(algo, options)


def test_a_sweep_file_with_a_bad_sb3_value_fails_when_read():
    data = {"sweep": {"trainer": "sb3:sac"}, "set": {"learning_starts": 1000},
            "space": {"ent_coef": ["auto_0.01", "auto_x"], "seed": [0]}}
    with pytest.raises(InputError, match=r"s.toml: \[space\] trial t0001 \(ent_coef=auto_x\): "
                                         "ent_coef = 'auto_x'"):
        parse_spec(data, "s.toml")
    data["space"]["ent_coef"] = ["auto_0.01", 0.001]
    assert parse_spec(data, "s.toml").space["ent_coef"] == ["auto_0.01", 0.001]


def test_every_checked_keyword_is_one_the_algorithm_takes():
    import inspect

    sb3 = pytest.importorskip("stable_baselines3")
    for algo, keys in ALGO_KEYS.items():
        taken = set(inspect.signature(getattr(sb3, algo.upper()).__init__).parameters)
        assert set(keys) - {"policy_kwargs"} <= taken, algo


def test_what_passes_is_what_sb3_builds():
    """SAC with ent_coef "auto_0.01" starts its tuned coefficient at 0.01; PPO's searched
    keywords reach the model (log-std, advantage normalisation, gSDE, rollout size)."""
    pytest.importorskip("stable_baselines3")
    torch = pytest.importorskip("torch")
    from stable_baselines3 import PPO, SAC

    from suspensionlab.envs.sb3_vec_env import SB3VecEnv

    env = SB3VecEnv(2, "paper", max_steps=20)
    sac_opts = {"ent_coef": "auto_0.01", "learning_starts": 10, "train_freq": (2, "step"),
                "gradient_steps": 2, "batch_size": 8, "buffer_size": 100,
                "policy_kwargs": {"net_arch": [8, 8]}}
    check_sb3_options("sac", sac_opts)
    sac = SAC("MlpPolicy", env, device="cpu", seed=0, **sac_opts)
    assert math.isclose(float(torch.exp(sac.log_ent_coef.detach())), 0.01, rel_tol=1e-6)
    ppo_opts = {"n_steps": 8, "batch_size": 8, "n_epochs": 1, "normalize_advantage": False,
                "use_sde": True, "ent_coef": 0.01,
                "policy_kwargs": {"net_arch": [8, 8], "log_std_init": -2.0}}
    check_sb3_options("ppo", {**ppo_opts, "n_envs": 2})
    ppo = PPO("MlpPolicy", env, device="cpu", seed=0, **ppo_opts)
    assert float(ppo.policy.log_std.detach().mean()) == -2.0 and ppo.use_sde
    assert ppo.normalize_advantage is False and ppo.rollout_buffer.buffer_size == 8
