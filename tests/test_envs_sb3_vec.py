"""SB3VecEnv against SB3's DummyVecEnv over single SuspensionEnvs; SB3 TD3 trains on it."""

import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from gymnasium.vector import AutoresetMode  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv  # noqa: E402

from suspensionlab.common.validation import InputError  # noqa: E402
from suspensionlab.envs import SuspensionEnv, SuspensionVectorEnv  # noqa: E402
from suspensionlab.envs.sb3_vec_env import SB3VecEnv  # noqa: E402

N = 5
MAX_STEPS = 40
STEPS = 130                # three autoresets at least
CASES = {
    "paper": ("paper", {}),
    # stroke terminations at different times, spec and speed drawn per episode
    "iso-terminations": ("iso", {"roads": ("iso:C", "iso:D"), "stroke": 0.025,
                                 "speed": (15.0, 25.0), "observation": "preview:2"}),
}
TOL = 1e-9
"""Float32 observations and rewards; batched and single road generation differ by ~1e-16 m
(tests/test_envs_vector.py), far below float32 rounding, so obs agree to 1 ulp."""
INFO_TOL = 1e-7
"""Step info [N, m/s², W]: the forces carry that 1e-16 m times k_w = 1.5e5 N/m."""


def _pair(case):
    config, kwargs = CASES[case]
    ours = SB3VecEnv(N, config, max_steps=MAX_STEPS, **kwargs)
    theirs = DummyVecEnv([lambda: SuspensionEnv(config, max_steps=MAX_STEPS, **kwargs)
                          for _ in range(N)])
    return ours, theirs


@pytest.mark.parametrize("case", list(CASES))
def test_same_transitions_as_dummy_vec_env_through_autoresets(case):
    ours, theirs = _pair(case)
    assert isinstance(ours, VecEnv) and ours.num_envs == N
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    assert ours.seed(11) == theirs.seed(11) == [11 + i for i in range(N)]
    np.testing.assert_allclose(ours.reset(), theirs.reset(), rtol=1e-6, atol=TOL)
    assert ours.reset_infos == theirs.reset_infos
    rng = np.random.default_rng(3)
    n_ends = n_terms = n_truncs = 0
    for _ in range(STEPS):
        actions = rng.uniform(-1, 1, (N, 2)).astype(np.float32)
        o1, r1, d1, i1 = ours.step(actions)
        o2, r2, d2, i2 = theirs.step(actions)
        assert o1.dtype == o2.dtype and r1.dtype == r2.dtype and d1.dtype == d2.dtype
        np.testing.assert_allclose(o1, o2, rtol=1e-6, atol=TOL)
        np.testing.assert_allclose(r1, r2, rtol=1e-6, atol=TOL)
        np.testing.assert_array_equal(d1, d2)
        for a, b in zip(i1, i2, strict=True):
            assert set(a) == set(b)
            assert a["TimeLimit.truncated"] == b["TimeLimit.truncated"]
            for key, value in b.items():
                if key == "terminal_observation":
                    np.testing.assert_allclose(a[key], value, rtol=1e-6, atol=TOL)
                elif key == "termination_reason":
                    assert a[key] == value
                elif key != "TimeLimit.truncated":
                    assert abs(a[key] - value) <= INFO_TOL, key
        assert ours.reset_infos == theirs.reset_infos
        n_ends += int(d2.sum())
        n_truncs += sum(b["TimeLimit.truncated"] for b in i2)
        n_terms += sum("termination_reason" in b for b in i2)
    assert n_ends >= 2 * N                           # the autoresets were exercised
    assert n_truncs >= N
    if case == "iso-terminations":
        assert n_terms >= 1 and n_truncs < n_ends    # and terminations that are not time limits


def test_seed_is_used_once_and_reseeding_repeats():
    ours, _ = _pair("paper")
    ours.seed(5)
    ours.reset()
    road_a = ours.venv._batch.loop.road.copy()
    ours.reset()                                     # seeds used once: new roads
    road_b = ours.venv._batch.loop.road.copy()
    ours.seed(5)
    ours.reset()
    assert not np.array_equal(road_a, road_b)
    np.testing.assert_array_equal(ours.venv._batch.loop.road, road_a)


def test_attr_method_render_and_options():
    env = SB3VecEnv(3, "paper", max_steps=10, step_info=False)
    assert env.get_attr("render_mode") == [None] * 3
    assert env.get_attr("num_envs", indices=[0, 2]) == [3, 3]
    assert env.env_is_wrapped(object) == [False] * 3
    assert env.render() is None and env.render_mode is None
    env.set_attr("custom", 1.5)
    assert env.get_attr("custom", 1) == [1.5]
    with pytest.raises(InputError, match="set_attr indices"):
        env.set_attr("custom", 2.0, indices=[1])
    env.set_options({"speed": 2.0})
    env.reset()
    assert [i["speed"] for i in env.reset_infos] == [2.0] * 3
    obs, rew, done, infos = env.step(np.zeros((3, 2), dtype=np.float32))
    assert set(infos[0]) == {"TimeLimit.truncated"}            # step_info=False
    with pytest.raises(InputError, match="autoreset_mode"):
        SB3VecEnv(SuspensionVectorEnv(2, "paper"))
    same = SuspensionVectorEnv(2, "paper", autoreset_mode=AutoresetMode.SAME_STEP)
    assert SB3VecEnv(same).venv is same


def test_importing_the_module_does_not_import_torch():
    code = ("import sys, suspensionlab.envs.sb3_vec_env; "
            "assert 'torch' not in sys.modules and 'stable_baselines3' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_td3_trains_on_the_batched_env():
    """A few hundred steps: SB3's TD3 collects from 4 sub-envs at once, through autoresets,
    and updates (a smoke test of the integration, not of learning)."""
    torch = pytest.importorskip("torch")
    from stable_baselines3 import TD3
    from stable_baselines3.common.vec_env import VecMonitor

    torch.set_num_threads(1)
    env = VecMonitor(SB3VecEnv(4, "paper", max_steps=50))
    model = TD3("MlpPolicy", env, learning_starts=100, train_freq=(1, "step"),
                gradient_steps=1, batch_size=32, policy_kwargs={"net_arch": [16, 16]}, seed=0,
                device="cpu")
    model.learn(total_timesteps=400)
    assert model.num_timesteps == 400 and model.replay_buffer.size() == 100   # 400 / 4 envs
    assert len(model.ep_info_buffer) == 8                 # 4 envs × 2 episodes of 50 steps
    done = model.replay_buffer.dones[:100]
    assert done.sum() == 8 and np.all(model.replay_buffer.timeouts[:100][done > 0])
    obs = env.reset()
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.shape == (4, 2) and np.all(np.abs(actions) <= 1)


def test_sb3_run_stops_on_its_cpu_budget_and_scales_observations(tmp_path):
    """A TD3 run with a 1 s CPU budget stops by it; on_step sees the steps and the clock;
    the scaled env and the returned policy see observations times obs_scale."""
    pytest.importorskip("stable_baselines3")
    from suspensionlab.agents.sb3_trainer import _scaled_env, train_sb3
    from suspensionlab.envs.sb3_vec_env import SB3VecEnv

    seen = []
    kw = dict(n_envs=2, learning_starts=50, batch_size=16, noise_sigma=0.1,
              obs_scale=(10, 4, 3, 10, 4, 3))
    # The same run once, untimed, so that what a process does once (numba compiling or
    # loading the env's kernels, 10-30 CPU-s on a cold cache; torch's first update) is not
    # charged to the budget below, which is about the run.
    train_sb3("td3", tmp_path / "warm", "paper", {"max_steps": 50}, timesteps=60, **kw)
    out = train_sb3("td3", tmp_path / "run", "paper", {"max_steps": 50}, timesteps=10**9,
                    seconds=1.0, clock="cpu", on_step=lambda n, t, p: seen.append((n, t)),
                    **kw)
    assert out["stopped_by"] == "seconds" and 1.0 <= out["cpu_s"] < 5.0
    assert seen[0][0] == 2 and all(b[0] - a[0] == 2 and b[1] >= a[1]
                                   for a, b in zip(seen, seen[1:], strict=False))
    assert seen[-1][1] >= 1.0 > seen[-2][1] and out["timesteps"] == seen[-1][0]
    scale = np.array([10, 4, 3, 10, 4, 3], dtype=np.float32)
    a, b = SB3VecEnv(2, "paper"), _scaled_env(SB3VecEnv(2, "paper"), scale)
    a.seed(3)
    b.seed(3)
    np.testing.assert_array_equal(b.reset(), a.reset() * scale)
    model = out["policy"].model
    obs = np.random.default_rng(0).normal(size=(4, 6)).astype(np.float32)
    np.testing.assert_allclose(out["policy"].act(obs),
                               np.clip(model.policy.predict(obs * scale, deterministic=True)[0],
                                       -1, 1), atol=1e-6)


def test_sb3_checkpoint_is_one_pair_and_a_run_resumes_from_it(tmp_path):
    """After each chunk the parameters and the counters are replaced as one pair
    (`common.fileset`); a second call on the run folder continues from the counters."""
    pytest.importorskip("stable_baselines3")
    from suspensionlab.agents.sb3_trainer import PARAMS_FILE, STATE_FILE, train_sb3

    kw = dict(n_envs=2, learning_starts=20, batch_size=16, noise_sigma=0.1)
    first = train_sb3("td3", tmp_path, "paper", {"max_steps": 20}, timesteps=40, **kw)
    state = json.loads((tmp_path / STATE_FILE).read_text())
    assert (tmp_path / PARAMS_FILE).is_file() and state["timesteps"] == first["timesteps"]
    again = train_sb3("td3", tmp_path, "paper", {"max_steps": 20}, timesteps=60, **kw)
    assert again["timesteps"] == 60 > first["timesteps"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([PARAMS_FILE, STATE_FILE])
