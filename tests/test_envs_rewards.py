"""Reward functions on hand-made inputs, the stepped Wk filter, rewards inside the env."""

import numpy as np
import pytest
from scipy import signal

from suspensionlab.envs import (
    RewardConfig,
    StepOutputs,
    SuspensionEnv,
    WkFilter,
    acceleration_reward,
    comfort_reward,
    compute_reward,
    paper_reward,
    velocity_acceleration_reward,
)
from suspensionlab.rollout.iso2631 import wk_response, wk_sos

V_B = np.array([0.2, -0.5, 0.0])          # ẋ_b(t+1) [m/s]
A_B = np.array([-3.0, 1.0, 0.25])         # ẍ_b(t) [m/s²]


def test_paper_reward_by_hand():
    np.testing.assert_allclose(paper_reward(V_B), [-0.02, -0.05, 0.0], rtol=1e-15)
    np.testing.assert_allclose(paper_reward(V_B, w_v=2.0), [-0.4, -1.0, 0.0], rtol=1e-15)


def test_acceleration_reward_by_hand():
    np.testing.assert_allclose(acceleration_reward(A_B), [-0.03, -0.01, -0.0025], rtol=1e-15)


def test_velocity_acceleration_reward_by_hand():
    r = velocity_acceleration_reward(V_B, A_B, w_v=1.0, w_a=0.1)
    np.testing.assert_allclose(r, [-(0.2 + 0.3), -(0.5 + 0.1), -(0.0 + 0.025)], rtol=1e-15)


def test_comfort_reward_by_hand():
    static = 4855.95                                   # (450 + 45)·9.81 N
    a_w = np.array([0.5, -2.0, 0.0])
    deflection = np.array([0.05, -0.12, 0.1])          # limit 0.08: excess 0, 0.04, 0.02 m
    tyre = np.array([-6000.0, 100.0, 4855.95])         # excess 1144.05, 0, 0 N
    r = comfort_reward(a_w, deflection, tyre, static, travel_limit=0.08, w_c=0.1,
                       w_travel=2.0, w_tyre=3.0)
    expected = [-(0.05 + 0.0 + 3.0 * 1144.05 / static),
                -(0.2 + 2.0 * 0.04 / 0.08 + 0.0),
                -(0.0 + 2.0 * 0.02 / 0.08 + 0.0)]
    np.testing.assert_allclose(r, expected, rtol=1e-12)


def test_compute_reward_dispatches_by_name():
    out = StepOutputs(v_b=V_B, a_b=A_B, deflection=np.zeros(3), tyre_force=np.zeros(3),
                      a_w=np.ones(3))
    np.testing.assert_array_equal(compute_reward(RewardConfig(), out, 1.0), paper_reward(V_B))
    np.testing.assert_array_equal(compute_reward(RewardConfig("acceleration", w_a=0.5), out, 1.0),
                                  acceleration_reward(A_B, 0.5))
    np.testing.assert_array_equal(
        compute_reward(RewardConfig("velocity_acceleration", w_v=0.3, w_a=0.2), out, 1.0),
        velocity_acceleration_reward(V_B, A_B, 0.3, 0.2))
    np.testing.assert_array_equal(compute_reward(RewardConfig("comfort", w_c=0.7), out, 1.0),
                                  np.full(3, -0.7))


def test_wk_filter_stepped_equals_sosfilt():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(4, 300))
    filt = WkFilter(4, 100.0)
    y = np.stack([filt.step(x[:, k]) for k in range(300)], axis=1)
    np.testing.assert_allclose(y, signal.sosfilt(wk_sos(100.0), x, axis=1), rtol=0, atol=1e-12)
    filt.reset(np.array([1]))
    assert np.all(filt.zi[1] == 0) and np.any(filt.zi[0] != 0)


def test_wk_filter_at_the_control_rate_follows_the_standard():
    """At fs = 100 Hz: within 0.1 dB of the analog Wk up to 10 Hz, 1.3 dB at 20 Hz."""
    f = np.array([0.5, 1.0, 2.0, 4.0, 6.3, 10.0])
    _, h = signal.sosfreqz(WkFilter(1, 100.0).sos, worN=f, fs=100.0)
    db = 20 * np.log10(np.abs(h) / np.abs(wk_response(f)))
    assert np.abs(db).max() < 0.1
    _, h20 = signal.sosfreqz(WkFilter(1, 100.0).sos, worN=[20.0], fs=100.0)
    assert abs(20 * np.log10(abs(h20[0]) / abs(wk_response(np.array([20.0]))[0]))) < 1.3


@pytest.mark.parametrize("reward", ["acceleration", "velocity_acceleration", "comfort"])
def test_env_rewards_are_the_functions_of_the_step_outputs(reward):
    """Reward of step t from its info and the next step's (start of t+1 = end of t)."""
    cfg = RewardConfig(reward, w_v=0.2, w_a=0.05, w_c=0.3, travel_limit=0.01)
    env = SuspensionEnv("iso", roads="iso:D", reward=cfg, max_steps=200, stroke=None)
    env.reset(seed=2)
    rng = np.random.default_rng(1)
    rewards, infos, v_b = [], [], []
    for _ in range(200):
        _, r, *_, info = env.step(rng.uniform(-1, 1, 2))
        rewards.append(r)
        infos.append(info)
        v_b.append(env._batch.loop.state[0, 2])
    a_b = np.array([i["a_b"] for i in infos])
    defl = np.array([i["deflection"] for i in infos])[1:]
    tyre = np.array([i["tyre_force"] for i in infos])[1:]
    v_b = np.array(v_b)
    if reward == "acceleration":
        expected = acceleration_reward(a_b, 0.05)
    elif reward == "velocity_acceleration":
        expected = velocity_acceleration_reward(v_b, a_b, 0.2, 0.05)
    else:
        a_w = signal.sosfilt(wk_sos(100.0), a_b)
        expected = comfort_reward(a_w[:-1], defl, tyre, env.config.params.static_tyre_load,
                                  0.01, 0.3, 1.0, 1.0)
        assert np.any(np.abs(defl) > 0.01)                 # the travel penalty is exercised
    np.testing.assert_allclose(rewards[:len(expected)], expected, rtol=1e-10, atol=1e-12)


def test_bad_reward_config():
    with pytest.raises(ValueError, match="reward"):
        RewardConfig("smooth")
    with pytest.raises(ValueError, match="reward.w_v"):
        RewardConfig(w_v=-1.0)
