"""Actuator dynamics on the half and full car: every corner's (c_a, k_a) columns.

The stages are column-generic (tests/test_actuation.py checks them on the quarter car);
here: a delay shifts a car's whole response by d steps bit for bit, a lag and a rate
limit shape every corner's setting as their closed forms, the semi-active damper only
dissipates at every corner, and the car env honours its ``actuator_*`` fields.
"""

import numpy as np
import pytest

from suspensionlab.actuation import ActuatorModel, setting_ranges
from suspensionlab.controllers import ReplayController
from suspensionlab.envs import EnvConfig, SuspensionVectorEnv
from suspensionlab.roads import road_from_spec
from suspensionlab.rollout import Rollout, simulate
from suspensionlab.vehicle.corner_car import FullCar, HalfCar
from suspensionlab.vehicle.full_car import COMMONROAD as FULL

DT = 0.01
MODELS = [HalfCar(), FullCar()]


class Constant:
    """Commands one fixed action, whatever it sees."""

    name, observation = "constant", "paper"

    def __init__(self, action) -> None:
        self.a = np.asarray(action, dtype=np.float64)

    def reset(self, n, rng=None):
        pass

    def act(self, obs):
        return np.broadcast_to(self.a, (len(obs), self.a.size)).copy()


@pytest.mark.parametrize("model", MODELS, ids=["half", "full"])
def test_delay_shifts_a_car_response_by_d_steps(model):
    """Every corner's road flat for s > d steps, then rough (each its own). The undelayed
    run starts d steps into it, the delayed one at its beginning; with the same open-loop
    commands the delayed run's row k + d is the undelayed run's row k, bit for bit: state
    and every output of every corner."""
    d, m, steps, s, C = 3, 3, 80, 10, model.n_corners
    n_road = Rollout(model, 1, DT, steps, m).n_road
    h = np.zeros((C, n_road + d * m))
    for c in range(C):
        rough = road_from_spec("iso:D", np.random.default_rng(c), length=60.0).sample(
            10.0, DT / m, n_road + d * m)
        h[c, s * m:] = rough[s * m:] - rough[s * m]
    cmds = np.random.default_rng(2).uniform(-1, 1, (steps, model.n_actuators))

    def run(heights, actuator):
        loop = Rollout(model, 1, DT, steps, m, actuator=actuator)
        loop.reset(np.array([0]), heights[None, :, :n_road])
        rows = []
        for k in range(steps):
            state = loop.state.copy()
            out = loop.step(cmds[k][None]).outputs
            rows.append(np.concatenate([state[0]] + [np.ravel(out[n][0]) for n in sorted(out)]))
        return np.array(rows)

    fast = run(h[:, d * m:], None)
    slow = run(h, ActuatorModel(delay=d))
    np.testing.assert_array_equal(slow[d:], fast[:-d])
    assert np.abs(fast[s:, 0]).max() > 1e-4                     # the body did move
    assert np.abs(fast[:s - d, :model.n_states]).max() == 0.0    # at rest while flat


@pytest.mark.parametrize("model", MODELS, ids=["half", "full"])
def test_lag_and_rate_limit_shape_every_corner_setting(model):
    """A constant full command from rest: with a lag τ each corner's c_a and k_a are the
    commanded setting times 1 − exp(−(k+1)·dt/τ); with a rate limit r [ranges/s] each
    column ramps by r·range·dt per step until it reaches the command."""
    road = road_from_spec("iso:C", np.random.default_rng(0), length=100.0)
    ones = np.ones(model.n_actuators)
    target = model.actuator(ones[None])[0].reshape(-1, 2)          # (C, [c_a, k_a])
    steps, tau, rate = 60, 0.04, 5.0
    lagged = simulate(model, road, Constant(ones), steps=steps, speed=15.0, substeps=2,
                      actuator=ActuatorModel(lag=tau))
    k = np.arange(1, steps + 1)[:, None]
    shape = -np.expm1(-k * DT / tau)
    np.testing.assert_allclose(lagged.c_a[0], shape * target[:, 0], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(lagged.k_a[0], shape * target[:, 1], rtol=1e-12, atol=1e-9)
    ramped = simulate(model, road, Constant(ones), steps=steps, speed=15.0, substeps=2,
                      actuator=ActuatorModel(rate=rate))
    span = setting_ranges(model).reshape(-1, 2)
    np.testing.assert_allclose(ramped.c_a[0], np.minimum(k * rate * span[:, 0] * DT,
                                                         target[:, 0]), rtol=1e-12)
    np.testing.assert_allclose(ramped.k_a[0], np.minimum(k * rate * span[:, 1] * DT,
                                                         target[:, 1]), rtol=1e-12)
    assert np.all(ramped.c_a[0, -1] == target[:, 0])               # reached the command


def test_semi_active_full_car_only_dissipates_at_every_corner():
    """Random actions on a rough two-track road: k_a = 0, c_a in range and F_a·ḋ <= 0 at
    every corner and sample; the seed's actuator on the same rollout injects power."""
    model = FullCar()
    road = road_from_spec("iso2:D", np.random.default_rng(3), length=200.0)
    actions = np.random.default_rng(4).uniform(-1, 1, (1, 300, model.n_actuators))
    rec = simulate(model, road, ReplayController(actions, "r"), steps=300, speed=20.0,
                   substeps=2, actuator=ActuatorModel(lag=0.01, semi_active=(50.0, 500.0)))
    assert rec.actuator_power.shape == (1, 300, 4)
    assert np.all(rec.actuator_power <= 0.0) and np.all(rec.actuator_power.min(axis=1) < -1.0)
    np.testing.assert_array_equal(rec.k_a, 0.0)
    assert np.all((rec.c_a >= 50.0) & (rec.c_a <= 500.0))
    seed = simulate(model, road, ReplayController(actions, "r"), steps=300, speed=20.0,
                    substeps=2)
    assert seed.actuator_power.max() > 1.0


def test_full_car_env_delays_every_corner():
    """FullCar env with actuator_delay = 2: each corner's c_a and k_a in the step info are
    the passive 0 for two steps, then the commanded setting."""
    env = SuspensionVectorEnv(2, EnvConfig(params=FULL, max_steps=10, stroke=None,
                                           actuator_delay=2))
    env.reset(seed=0)
    a = np.linspace(-0.9, 0.9, 8)[None].repeat(2, axis=0)
    want = FullCar().actuator(a)[0].reshape(-1, 2)
    for k in range(4):
        info = env.step(a)[4]
        c_a, k_a = info["c_a"], info["k_a"]
        assert c_a.shape == (2, 4)
        if k < 2:
            assert np.all(c_a == 0.0) and np.all(k_a == 0.0)
        else:
            np.testing.assert_array_equal(c_a, np.broadcast_to(want[:, 0], (2, 4)))
            np.testing.assert_array_equal(k_a, np.broadcast_to(want[:, 1], (2, 4)))
