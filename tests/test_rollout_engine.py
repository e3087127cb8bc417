"""The one closed loop: `simulate` and the vector env run the same arithmetic.

For an active controller and every observation set, the vector env's
observations, rewards and step infos equal `simulate`'s observations (what
the controller was given), rewards and records, bit for bit up to the env's
float32 observations. A change to either path alone (the measured ẍ_b, the
road velocity, the reward's inputs) fails here.
"""

import numpy as np
import pytest

from suspensionlab.envs import EnvConfig, RewardConfig, SuspensionVectorEnv
from suspensionlab.roads import paper_iso_road, road_from_spec
from suspensionlab.roads.paper import PAPER_DT
from suspensionlab.rollout import Rollout, sample_roads, simulate
from suspensionlab.rollout.observations import dimension, layout
from suspensionlab.vehicle import QuarterCar, QuarterCarParams


class Recorder:
    """An active, deterministic controller that keeps every observation it is given."""

    name = "recorder"

    def __init__(self, observation: str) -> None:
        self.observation = observation
        self.seen: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []

    def reset(self, n, rng=None):
        self.seen, self.actions = [], []

    def act(self, obs):
        self.seen.append(np.array(obs))
        s = np.tanh(obs.sum(axis=1) * 3.0)
        self.actions.append(np.stack([s, -0.7 * s + 0.2 * np.sin(len(self.seen))], axis=1))
        return self.actions[-1]


@pytest.mark.parametrize("observation", ["paper", "extended", "preview:4", "state"])
@pytest.mark.parametrize("reward", ["paper", "velocity_acceleration", "comfort"])
@pytest.mark.parametrize("c_w", [0.0, 300.0])
def test_simulate_and_vector_env_agree(observation, reward, c_w):
    params = QuarterCarParams(c_w=c_w)
    steps, m, speed = 40, 3, 12.0
    roads = [road_from_spec("iso:D", np.random.default_rng(s), length=100.0) for s in (1, 2)]
    ctrl = Recorder(observation)
    rec = simulate(QuarterCar(params), roads, ctrl, dt=PAPER_DT, steps=steps, speed=speed,
                   substeps=m, reward=RewardConfig(name=reward))
    config = EnvConfig(params=params, roads=("iso:D",), speed=speed, max_steps=steps,
                       substeps=m, observation=observation, reward=reward, stroke=None)
    env = SuspensionVectorEnv(2, config)
    obs, _ = env.reset(seed=0, options={"road": roads})
    for k in range(steps):       # the env gets the actions simulate's controller chose
        np.testing.assert_array_equal(obs, ctrl.seen[k].astype(np.float32))
        obs, r, term, trunc, info = env.step(ctrl.actions[k])
        np.testing.assert_array_equal(r, rec.rewards[:, k])
        for key in ("a_b", "deflection", "tyre_force", "k_a", "c_a", "actuator_force"):
            np.testing.assert_array_equal(info[key], rec.signals[key][:, k])
        assert not term.any() and trunc.all() == (k == steps - 1)
    assert dimension(observation) == obs.shape[1]


def test_measured_acceleration_is_the_previous_setting_on_the_current_state():
    """The extended set's ẍ_b(t) is the accelerometer at t: state of t, setting of step t−1."""
    ctrl = Recorder("extended")
    road = paper_iso_road("E", np.random.default_rng(3))
    rec = simulate(None, road, ctrl, steps=30)
    col = layout("extended")["a_b"].start
    p = QuarterCar().params
    for k in range(1, 30):
        d = rec.x_b[0, k] - rec.x_w[0, k]
        d_dot = rec.v_b[0, k] - rec.v_w[0, k]
        f = -(p.k_b + rec.k_a[0, k - 1]) * d - (p.c_b + rec.c_a[0, k - 1]) * d_dot
        assert ctrl.seen[k][0, col] == pytest.approx(f / p.m_b, rel=1e-12, abs=1e-12)
    assert ctrl.seen[0][0, col] == 0.0          # at rest, passive setting


class _Corners:
    """A stand-in vehicle with given corner offsets and tracks."""

    def __init__(self, offsets, tracks):
        self.corner_offsets, self.corner_tracks = offsets, tracks


def test_corner_offsets_delay_the_road_exactly():
    """A corner L metres behind reads the same profile L/v later, at the sub-step grid."""
    road = road_from_spec("iso:C", np.random.default_rng(0), length=50.0)
    speed, dt_sub, L = 10.0, 0.001, 2.5
    h = sample_roads([road], [speed], _Corners((0.0, L), (0, 0)), dt_sub, 3000)
    lag = round(L / speed / dt_sub)
    np.testing.assert_allclose(h[0, 1, lag:], h[0, 0, :-lag], rtol=0, atol=1e-15)
    assert np.all(h[0, 1, :lag] == road.height[0])


def test_corner_offsets_between_samples_interpolate_the_profile():
    """An offset that is not a whole number of sub-steps reads the linearly interpolated
    profile (the rear axle of a real car), not the nearest sample."""
    from suspensionlab.roads import RoadProfile

    x = np.linspace(0.0, 20.0, 201)
    road = RoadProfile(x, np.sin(x))
    speed, dt_sub, L = 10.0, 0.001, 2.5437
    h = sample_roads([road], [speed], _Corners((0.0, L), (0, 0)), dt_sub, 1500)
    t = dt_sub * np.arange(1500)
    np.testing.assert_allclose(h[0, 1], np.interp(speed * t - L, x, np.sin(x)), atol=1e-15)


def test_two_track_roads_feed_each_corner_its_track():
    from suspensionlab.roads.two_track import iso8608_two_track

    road = iso8608_two_track("C", 60.0, np.random.default_rng(1), track=1.4)
    h = sample_roads([road], [10.0], _Corners((0.0, 0.0, 2.0, 2.0), (0, 1, 0, 1)), 0.001,
                     2000)
    np.testing.assert_array_equal(h[0, 0], road.left.sample(10.0, 0.001, 2000))
    np.testing.assert_array_equal(h[0, 1], road.right.sample(10.0, 0.001, 2000))
    np.testing.assert_allclose(h[0, 3, 200:], h[0, 1, :-200], atol=1e-15)    # rear right


def test_rollout_rejects_a_wrong_action_shape():
    loop = Rollout(QuarterCar(), 3, 0.01, 10)
    loop.reset(np.arange(3), np.zeros((3, 1, loop.n_road)))
    with pytest.raises(ValueError, match=r"\(3, 2\)"):
        loop.step(np.zeros((3, 1)))
