"""SuspensionVectorEnv against N single envs, autoreset modes, batched roads, partial resets."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from suspensionlab.envs import PAPER_ENV, SuspensionEnv, SuspensionVectorEnv
from suspensionlab.envs.episode_roads import draw_episodes
from suspensionlab.roads import paper_iso_road

N = 8
MAX_STEPS = 50
STEPS = 130            # two autoresets at least
CASES = {
    # the seed's roads: one batched matrix product for all resetting envs
    "paper": ("paper", {}),
    # spec and speed drawn per episode before the road
    "iso-draws": ("iso", {"roads": ("iso:B", "iso:D"), "speed": (15.0, 25.0),
                          "observation": "extended"}),
    # stroke terminations at different times: envs leave lockstep
    "iso-terminations": ("iso", {"roads": ("iso:C", "iso:D"), "stroke": 0.025,
                                 "observation": "preview:3"}),
}
TOL = 1e-12
"""States [m, m/s] and rewards. Batched and single road generation differ by ~1e-16 m (matrix
products of different sizes), which the tyre stiffness k_w = 1.5e5 N/m turns into 1e-10 N."""
INFO_TOL = {"tyre_force": 1e-9, "actuator_force": 1e-9, "suspension_force": 1e-9, "a_b": 1e-11,
            "actuator_power": 1e-9}


def _single_step(env, action, done, mode):
    """A single env driven with the vector env's autoreset rule."""
    if mode is AutoresetMode.NEXT_STEP and done:
        obs, _ = env.reset()
        return obs, 0.0, False, False, {}, None
    obs, r, term, trunc, info = env.step(action)
    final = None
    if mode is AutoresetMode.SAME_STEP and (term or trunc):
        final = (obs, info)
        obs, _ = env.reset()
    return obs, r, term, trunc, info, final


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("case", list(CASES))
def test_vector_env_matches_single_envs_through_autoreset(case, mode):
    config, kwargs = CASES[case]
    vec = SuspensionVectorEnv(N, config, autoreset_mode=mode, max_steps=MAX_STEPS, **kwargs)
    singles = [SuspensionEnv(config, max_steps=MAX_STEPS, **kwargs) for _ in range(N)]
    obs, info = vec.reset(seed=100)
    for i, env in enumerate(singles):
        o, inf = env.reset(seed=100 + i)
        np.testing.assert_array_equal(obs[i], o)
        assert info["speed"][i] == inf["speed"] and info["_speed"][i]
    rng = np.random.default_rng(7)
    done = np.zeros(N, dtype=bool)
    n_ends = n_terminations = 0
    for _ in range(STEPS):
        actions = rng.uniform(-1.1, 1.1, (N, 2)).astype(np.float32)
        obs, rew, term, trunc, info = vec.step(actions)
        for i, env in enumerate(singles):
            o, r, te, tr, inf, final = _single_step(env, actions[i], done[i], mode)
            np.testing.assert_allclose(vec._batch.loop.state[i], env._batch.loop.state[0],
                                       rtol=0, atol=TOL)
            np.testing.assert_allclose(obs[i], o, rtol=1e-6, atol=1e-9)
            assert abs(rew[i] - r) <= TOL and (term[i], trunc[i]) == (te, tr)
            if not (final or inf):              # NEXT_STEP reset step: no step info
                assert not info.get("_a_b", np.zeros(N, bool))[i] and info["_speed"][i]
            for key, value in (final[1] if final else inf).items():
                holder = info["final_info"] if final else info
                assert holder[f"_{key}"][i]
                if key == "termination_reason":
                    assert holder[key][i] == value
                else:
                    assert abs(holder[key][i] - value) <= INFO_TOL.get(key, TOL), key
            if final:
                assert info["_final_obs"][i]
                np.testing.assert_allclose(info["final_obs"][i], final[0], rtol=1e-6, atol=1e-9)
            elif mode is AutoresetMode.SAME_STEP:
                assert not info.get("_final_obs", np.zeros(N, bool))[i]
            done[i] = te or tr
        n_ends += int(np.sum(term | trunc))
        n_terminations += int(np.sum(term))
    assert n_ends >= 2 * N
    if case == "iso-terminations":
        assert n_terminations >= 2
    else:
        assert n_terminations == 0


def test_batched_paper_roads_equal_paper_iso_road():
    seeds = [0, 1, 2, 12345, 99]
    roads, speeds = draw_episodes(PAPER_ENV, [np.random.default_rng(s) for s in seeds])
    assert list(speeds) == [1.0] * len(seeds)
    for s, road in zip(seeds, roads, strict=True):
        ref = paper_iso_road("E", np.random.default_rng(s))
        np.testing.assert_array_equal(road.distance, ref.distance)
        np.testing.assert_allclose(road.height, ref.height, rtol=0, atol=1e-12)
        assert road.name == ref.name and np.ptp(ref.height) > 0.05


def test_make_vec_passes_autoreset_mode_and_config():
    vec = gym.make_vec("suspensionlab/QuarterCarPaper-v0", num_envs=4,
                       autoreset_mode=AutoresetMode.SAME_STEP, max_steps=30)
    assert isinstance(vec, SuspensionVectorEnv)
    assert vec.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert vec.config.max_steps == 30 and vec.config.roads == ("paper:E",)
    assert vec.observation_space.shape == (4, 6) and vec.action_space.shape == (4, 2)
    assert vec.observation_space.dtype == np.float32


def test_step_info_layout():
    vec = SuspensionVectorEnv(3, "paper", max_steps=2)
    vec.reset(seed=0)
    vec.step(np.zeros((3, 2)))
    obs, rew, term, trunc, info = vec.step(np.zeros((3, 2)))
    assert trunc.all() and not term.any()
    for key in ("a_b", "deflection", "tyre_force", "k_a", "c_a", "actuator_force"):
        assert info[key].shape == (3,) and info[f"_{key}"].all()
    # NEXT_STEP: the step after the end resets, ignores the action, reward 0
    obs, rew, term, trunc, info = vec.step(np.ones((3, 2)))
    np.testing.assert_array_equal(obs, np.zeros((3, 6), dtype=np.float32))
    np.testing.assert_array_equal(rew, np.zeros(3))
    assert info["_speed"].all() and "a_b" not in info
    assert (vec._batch.loop.t == 0).all()


def test_partial_reset_with_mask():
    vec = SuspensionVectorEnv(3, "paper", autoreset_mode="Disabled", max_steps=20)
    vec.reset(seed=0)
    for _ in range(20):
        last, *_ = vec.step(np.full((3, 2), 0.5))
    with pytest.raises(RuntimeError, match="reset_mask"):
        vec.step(np.zeros((3, 2)))
    state = vec._batch.loop.state.copy()
    mask = np.array([False, True, False])
    obs, info = vec.reset(seed=50, options={"reset_mask": mask})
    np.testing.assert_array_equal(info["_speed"], mask)
    np.testing.assert_array_equal(obs[[0, 2]], last[[0, 2]])
    np.testing.assert_array_equal(obs[1], np.zeros(6, dtype=np.float32))
    np.testing.assert_array_equal(vec._batch.loop.state[[0, 2]], state[[0, 2]])
    single = SuspensionEnv("paper", max_steps=20)
    single.reset(seed=51)               # env 1 takes seed 50 + 1
    np.testing.assert_allclose(vec._batch.loop.road[:-1, 1, 0], single._batch.loop.road[:-1, 0, 0],
                               rtol=0, atol=TOL)
    with pytest.raises(RuntimeError, match="reset_mask"):   # envs 0 and 2 still ended
        vec.step(np.zeros((3, 2)))


def test_bad_actions_and_reset_options():
    vec = SuspensionVectorEnv(2, "paper")
    with pytest.raises(RuntimeError, match="before reset"):
        vec.step(np.zeros((2, 2)))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape"):
        vec.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="non-finite"):
        vec.step(np.array([[0.0, np.inf], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": np.zeros(2, dtype=bool)})
    with pytest.raises(ValueError, match="reset option"):
        vec.reset(options={"roads": None})
