"""SuspensionEnv: Gymnasium contract, seeding, observations, actions, episode ends."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import suspensionlab.envs as envs
from suspensionlab.common.validation import InputError
from suspensionlab.controllers import Passive
from suspensionlab.envs import SuspensionEnv, SuspensionVectorEnv
from suspensionlab.roads import RoadProfile, paper_hump_road, paper_iso_road
from suspensionlab.roads.paper import PAPER_DT
from suspensionlab.rollout.simulate import simulate

PAPER_ID = "suspensionlab/QuarterCarPaper-v0"
ISO_ID = "suspensionlab/QuarterCar-v0"


def _rollout(env, seed, n_steps, action_seed=0):
    """Observations, rewards and infos of n_steps seeded random actions."""
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(action_seed)
    out = [obs]
    rewards, infos = [], []
    for _ in range(n_steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(obs)
        rewards.append(r)
        infos.append(info)
        if term or trunc:
            break
    return np.array(out), np.array(rewards), infos


@pytest.mark.parametrize("env_id", [PAPER_ID, ISO_ID])
def test_check_env_passes(env_id):
    env = gym.make(env_id, max_steps=50)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # Unbounded observations are deliberate (velocities have no hard limit).
        warnings.filterwarnings("ignore", message=".*Box observation space m.*infinity")
        check_env(env.unwrapped)


def test_register_envs_is_idempotent_and_make_vec_is_native():
    envs.register_envs()
    envs.register_envs()
    for env_id in (PAPER_ID, ISO_ID):
        assert env_id in gym.registry
        vec = gym.make_vec(env_id, num_envs=3, max_steps=20)
        assert isinstance(vec.unwrapped, SuspensionVectorEnv)
        assert vec.num_envs == 3
    assert isinstance(gym.make(PAPER_ID).unwrapped, SuspensionEnv)


def test_the_car_ids_are_v1_and_v0_names_its_successor():
    """HalfCar-v1 and FullCar-v1 (ISO 8855 pitch) serve the cars; v0 (pitch nose up) is not
    registered, so Gymnasium's DeprecatedEnv error names v1 (as for its own envs)."""
    for name, n_obs in (("HalfCar", 12), ("FullCar", 24)):
        env = gym.make(f"suspensionlab/{name}-v1", max_steps=5)
        assert isinstance(env.unwrapped, SuspensionEnv)
        assert env.observation_space.shape == (n_obs,)
        assert f"suspensionlab/{name}-v0" not in gym.registry
        with pytest.raises(gym.error.DeprecatedEnv, match=f"{name}-v1"), \
                pytest.warns(DeprecationWarning, match="out of date"):  # Gymnasium's own note
            gym.make(f"suspensionlab/{name}-v0")


def test_the_old_class_names_are_deprecated_aliases_of_the_same_classes():
    import importlib
    import sys

    for module in ("suspensionlab.envs", "suspensionlab"):
        sys.modules[module].__dict__.pop("QuarterCarEnv", None)       # warn afresh
        sys.modules[module].__dict__.pop("QuarterCarVectorEnv", None)
        mod = importlib.import_module(module)
        with pytest.warns(DeprecationWarning, match="QuarterCarEnv is deprecated: it is "
                                                    "SuspensionEnv"):
            old = mod.QuarterCarEnv
        assert old is SuspensionEnv
        with pytest.warns(DeprecationWarning, match="SuspensionVectorEnv"):
            assert mod.QuarterCarVectorEnv is SuspensionVectorEnv
        with warnings.catch_warnings():
            warnings.simplefilter("error")                                 # once only
            assert mod.QuarterCarEnv is SuspensionEnv
        assert "QuarterCarEnv" not in mod.__all__
    sys.modules["suspensionlab.envs"].__dict__.pop("QuarterCarEnv")
    ns: dict = {}
    with pytest.warns(DeprecationWarning):
        exec("from suspensionlab.envs import QuarterCarEnv as Old", ns)  # noqa: S102
    assert ns["Old"] is SuspensionEnv


def test_paper_env_is_the_seed_set_up():
    c = gym.make(PAPER_ID).unwrapped.config
    assert (c.roads, c.speed, c.dt, c.max_steps, c.substeps, c.stroke) == (
        ("paper:E",), 1.0, 0.01, 1000, 1, None)
    assert (c.observation, c.reward.name, c.reward.w_v) == ("paper", "paper", 0.1)


def test_same_seed_same_rollout_and_other_seed_differs():
    a = _rollout(gym.make(ISO_ID, max_steps=40), seed=3, n_steps=40)
    b = _rollout(gym.make(ISO_ID, max_steps=40), seed=3, n_steps=40)
    c = _rollout(gym.make(ISO_ID, max_steps=40), seed=4, n_steps=40)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert [i["tyre_force"] for i in a[2]] == [i["tyre_force"] for i in b[2]]
    assert np.abs(a[0] - c[0]).max() > 1e-3


def test_paper_road_is_paper_iso_road_of_the_env_generator():
    env = SuspensionEnv("paper", observation="state")
    obs, info = env.reset(seed=11)
    # reset(seed=s) seeds np_random as Generator(PCG64(SeedSequence(s))), = default_rng(s)
    road = paper_iso_road("E", np.random.default_rng(11))
    assert info == {"speed": 1.0}
    np.testing.assert_allclose(env._batch.loop.road[:-1, 0, 0], road.height, rtol=0, atol=1e-12)
    # state set at t = 0: at rest on the road, [x_b, x_w, ẋ_b, ẋ_w, x_r, ẋ_r]
    x_r0 = road.height[0]
    np.testing.assert_allclose(obs, np.float32([x_r0, x_r0, 0, 0, x_r0, 0]), rtol=1e-6)


def test_first_observation_is_zero_in_the_paper_set():
    env = gym.make(PAPER_ID)
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (6,)
    np.testing.assert_array_equal(obs, np.zeros(6, dtype=np.float32))
    obs, *_ = env.step(np.zeros(2, dtype=np.float32))
    # After one step: ẋ_r(dt) = (x_r(dt) − x_r(0))/dt, the previous values still zero.
    road = paper_iso_road("E", np.random.default_rng(0))
    assert obs[2] == pytest.approx((road.height[1] - road.height[0]) / PAPER_DT, rel=1e-6)
    np.testing.assert_array_equal(obs[3:], np.zeros(3, dtype=np.float32))


@pytest.mark.parametrize("action, k_a, c_a", [
    ([0.5, -0.4], -1000.0, 300.0),          # a0 → c_a = 600·a0; a1 < 0 → k_a = 2500·a1
    ([-1.0, 0.2], 1000.0, -600.0),          # a1 > 0 → k_a = 5000·a1
    ([3.0, -7.0], -2500.0, 600.0),          # clipped to [-1, 1]
])
def test_action_mapping_and_clipping(action, k_a, c_a):
    env = gym.make(PAPER_ID)
    env.reset(seed=0)
    *_, info = env.step(np.array(action, dtype=np.float32))
    assert info["k_a"] == pytest.approx(k_a, abs=1e-3)
    assert info["c_a"] == pytest.approx(c_a, abs=1e-4)


def test_non_finite_action_raises():
    env = SuspensionEnv("paper")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))


def test_time_limit_is_truncation_not_termination():
    env = SuspensionEnv("paper", max_steps=5)
    env.reset(seed=0)
    ends = [env.step(np.zeros(2))[2:4] for _ in range(5)]
    assert ends == [(False, False)] * 4 + [(False, True)]


def test_stroke_terminates_with_reason_and_penalty():
    env = SuspensionEnv("iso", roads="iso:D", stroke=0.005, max_steps=1000)
    env.reset(seed=0)
    n_steps = 0
    term = False
    while not term and n_steps < 1000:
        _, r, term, trunc, info = env.step(np.zeros(2))
        n_steps += 1
    assert term and not trunc and n_steps < 1000
    assert info["termination_reason"] == "stroke_exceeded"
    deflection = env._batch.loop.state[0, 0] - env._batch.loop.state[0, 1]
    assert abs(deflection) > 0.005
    assert r == pytest.approx(-0.1 * abs(env._batch.loop.state[0, 2]) - 10.0, rel=1e-12)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_non_finite_state_terminates():
    x = np.linspace(0.0, 20.0, 3)
    road = RoadProfile(x, np.array([0.0, 1e307, 1e307]), name="cliff")
    env = SuspensionEnv("paper")
    env.reset(seed=0, options={"road": road})
    for _ in range(10):
        _, r, term, trunc, info = env.step(np.zeros(2))
        if term:
            break
    assert term and not trunc
    assert info["termination_reason"] == "non_finite_state"
    assert r == -10.0


def test_rollout_matches_simulate_on_a_given_road():
    """With options={"road": ...}, the env drives that road exactly as `simulate` does."""
    road = paper_hump_road()
    env = SuspensionEnv("paper", max_steps=300)
    obs, info = env.reset(seed=0, options={"road": road, "speed": 1.0})
    rec = simulate(None, road, Passive(), steps=300)
    infos, rewards = [], []
    for _ in range(300):
        obs, r, term, trunc, inf = env.step(np.zeros(2))
        infos.append(inf)
        rewards.append(r)
    for key in ("a_b", "deflection", "tyre_force", "actuator_force", "k_a", "c_a"):
        np.testing.assert_allclose([i[key] for i in infos], getattr(rec, key)[0],
                                   rtol=0, atol=1e-12)
    # reward of step t is −0.1·|ẋ_b(t+1)|
    np.testing.assert_allclose(rewards[:-1], -0.1 * np.abs(rec.v_b[0, 1:]), rtol=0, atol=1e-15)
    assert trunc and max(abs(i["a_b"]) for i in infos) > 1.0


def test_given_road_too_short_is_refused():
    env = SuspensionEnv("iso")
    with pytest.raises(InputError, match="must cover the episode"):
        env.reset(seed=0, options={"road": paper_hump_road()})     # 10 m, 200 m needed
    with pytest.raises(InputError, match="speed"):
        env.reset(seed=0, options={"road": paper_hump_road(), "speed": -1.0})


def test_roads_and_speed_range_are_drawn_per_episode():
    env = SuspensionEnv("iso", roads=("iso:A", "iso:D"), speed=(10.0, 30.0))
    speeds, classes = set(), set()
    env.reset(seed=5)
    for _ in range(8):
        _, info = env.reset()
        speeds.add(round(info["speed"], 9))
        classes.add(np.std(env._batch.loop.road[:-1, 0, 0]) > 0.011)   # rms ≈ 4 mm (A), 32 mm (D)
        assert 10.0 <= info["speed"] <= 30.0
    assert len(speeds) == 8 and classes == {True, False}


@pytest.mark.parametrize("observation, dim", [("state", 6), ("extended", 8), ("preview:5", 11)])
def test_observation_sets(observation, dim):
    env = SuspensionEnv("paper", observation=observation, max_steps=20)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (dim,) and env.observation_space.shape == (dim,)
    zr = env._batch.loop.road[:-1, 0, 0]
    if observation.startswith("preview"):
        np.testing.assert_allclose(obs[6:], zr[1:6] - zr[0], rtol=1e-6)
    for _ in range(3):
        obs, *_, info = env.step(np.array([0.3, -0.5]))
    if observation == "extended":
        # ẍ_b measured at t with the previous step's actuator setting
        b = env._batch.loop
        f = (-(15000.0 + info["k_a"]) * (b.state[0, 0] - b.state[0, 1])
             - (1500.0 + info["c_a"]) * (b.state[0, 2] - b.state[0, 3]))
        assert obs[7] == pytest.approx(f / 450.0, rel=1e-5)
    if observation.startswith("preview"):
        np.testing.assert_allclose(obs[6:], zr[4:9] - zr[3], rtol=1e-6)


@pytest.mark.parametrize("kwargs, field", [
    ({"reward": "speed"}, "reward"), ({"observation": "camera"}, "observation"),
    ({"max_steps": 0}, "max_steps"), ({"speed": (5.0, 1.0)}, "speed"),
    ({"stroke": -1.0}, "stroke"), ({"wheels": 4}, "env argument"),
])
def test_bad_config_names_the_field(kwargs, field):
    with pytest.raises(InputError, match=field):
        SuspensionEnv("paper", **kwargs)
