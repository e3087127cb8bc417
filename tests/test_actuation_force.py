"""The fully active force actuator u ∈ [−F_max, F_max]: bounds, power, the actuator
dynamics on it, LQR on it against the unconstrained linear closed loop (its exact
zero-order-hold solution)."""

import numpy as np
import pytest
from scipy.linalg import expm

from suspensionlab.actuation import ActuatorModel
from suspensionlab.common.validation import InputError
from suspensionlab.controllers.registry import make_controller
from suspensionlab.envs import SuspensionVectorEnv
from suspensionlab.envs.config import EnvConfig
from suspensionlab.roads.presets import road_from_spec
from suspensionlab.rollout.engine import Rollout, sample_roads
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle.linear import state_space
from suspensionlab.vehicle.model import QuarterCar


def test_actions_map_into_the_bounds_and_power_is_u_times_the_deflection_rate():
    env = SuspensionVectorEnv(4, EnvConfig(roads=("iso:D",), max_steps=30,
                                           actuator_force_max=1200.0))
    assert env.single_action_space.shape == (1,)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    seen = []
    for _ in range(30):
        a = rng.uniform(-3, 3, (4, 1)).astype(np.float32)
        *_, info = env.step(a)
        np.testing.assert_array_equal(info["u"], 1200.0 * np.clip(a[:, 0].astype(float), -1, 1))
        np.testing.assert_array_equal(info["actuator_force"], info["u"])
        seen.append(info["u"])
    assert np.abs(seen).max() == 1200.0 and "k_a" not in info
    car = QuarterCar(force_max=1200.0)
    s = np.array([[0.01, 0.0, 0.3, -0.1]])
    out = car.outputs(s, np.array([[500.0]]), np.zeros((1, 1)), None)
    assert out["actuator_power"][0] == pytest.approx(500.0 * 0.4)
    assert out["suspension_force"][0] == pytest.approx(-15000 * 0.01 - 1500 * 0.4 + 500.0)


def test_delay_and_lag_act_on_the_force():
    car = QuarterCar(force_max=1000.0)
    loop = Rollout(car, 2, 0.01, 20, actuator=ActuatorModel(delay=2))
    loop.reset(np.arange(2), np.zeros((2, 1, loop.n_road)))
    a = np.random.default_rng(2).uniform(-1, 1, (20, 2, 1))
    u = [loop.step(a[k]).outputs["u"] for k in range(20)]
    np.testing.assert_array_equal(u[0], 0.0)
    np.testing.assert_array_equal(np.array(u[2:]), 1000.0 * a[:-2, :, 0])
    lag = Rollout(car, 1, 0.01, 5, actuator=ActuatorModel(lag=0.02))
    lag.reset(np.arange(1), np.zeros((1, 1, lag.n_road)))
    got = [lag.step(np.ones((1, 1))).outputs["u"][0] for _ in range(5)]
    np.testing.assert_allclose(got, 1000.0 * (1 - np.exp(-0.01 * np.arange(1, 6) / 0.02)),
                               rtol=1e-12)


def test_lqr_on_a_large_force_actuator_is_the_unconstrained_linear_closed_loop():
    """F_max = 1e9 N never clips: the loop is u_k = −K z(t_k) held over each 0.01 s step on
    the linear model, 10 road sub-steps. Reference: the exact solution of
    ẋ = A x + B [x_r, u_k] over each road sub-step h with x_r and u_k held, the zero-order
    hold expm([[A, B], [0, 0]]·h) = [[Φ, Γ], [0, I]] (a closed form: nothing to converge).
    Tolerance 1e-7 m, 1e-5 m/s, and 1e-5 of the largest force on u (measured with the
    discrete gain: 7.3e-8 m in x_w, 4.3e-6 m/s in ẋ_w, 5.5e-3 N of 4.7 kN)."""
    car = QuarterCar(force_max=1e9)
    law = make_controller("lqr", vehicle=car)
    dt, m, steps, speed = 0.01, 10, 150, 20.0
    road = road_from_spec("iso:D", np.random.default_rng(4), length=speed * steps * dt + 5)
    rec = simulate(car, road, law, dt=dt, steps=steps, speed=speed, substeps=m)
    x_sub = sample_roads([road], [speed], car, dt / m, steps * m + 2)[0, 0]
    A, B, _, _ = state_space(car.params)                  # x = [x_b, ẋ_b, x_w, ẋ_w]
    E = expm(np.block([[A, B], [np.zeros((2, 6))]]) * (dt / m))
    Phi, Gamma = E[:4, :4], E[:4, 4:]
    y = np.array([x_sub[0], 0.0, x_sub[0], 0.0])
    ref, ref_u = [], []
    for k in range(steps):
        ref.append(y)
        z = np.array([y[0] - y[2], y[1], y[2] - x_sub[k * m], y[3]])
        u = float(-(law.K @ z)[0])
        ref_u.append(u)
        for j in range(m):
            y = Phi @ y + Gamma @ np.array([x_sub[k * m + j], u])
    ref = np.array(ref)
    assert np.abs(rec.u).max() > 100.0                    # the LQR works
    np.testing.assert_allclose(rec.x_b[0], ref[:, 0], atol=1e-7)
    np.testing.assert_allclose(rec.x_w[0], ref[:, 2], atol=1e-7)
    np.testing.assert_allclose(rec.v_b[0], ref[:, 1], atol=1e-5)
    np.testing.assert_allclose(rec.u[0], ref_u, atol=1e-5 * np.abs(ref_u).max())
    # A small bound clips: the applied force stays inside it.
    small = simulate(QuarterCar(force_max=50.0), road, make_controller(
        "lqr", vehicle=QuarterCar(force_max=50.0)), dt=dt, steps=steps, speed=speed,
        substeps=m)
    assert np.abs(small.u).max() == 50.0


@pytest.mark.parametrize("kwargs, field", [
    ({"actuator_force_max": 0.0}, "actuator_force_max"),
    ({"actuator_force_max": float("inf")}, "actuator_force_max"),
    ({"actuator_force_max": 1000.0, "actuator_semi_active": (0.0, 600.0)},
     "actuator_semi_active"),
])
def test_bad_force_settings_name_the_field(kwargs, field):
    with pytest.raises(InputError, match=field):
        EnvConfig(**kwargs)


def test_force_actuator_refusals():
    with pytest.raises(InputError, match="force_max"):
        QuarterCar(force_max=-5.0)
    with pytest.raises(InputError, match="controller"):
        make_controller("skyhook", vehicle=QuarterCar(force_max=1000.0))
    assert make_controller("passive", vehicle=QuarterCar(force_max=1000.0)).act(
        np.zeros((3, 4))).shape == (3, 1)


def test_lqr_on_the_force_actuator_is_the_discrete_design_and_beats_passive_on_the_hump():
    """`lqr` on the force actuator uses the discrete gain for the control step (the
    continuous one held over 10 ms chattered between ±F_max: hump mean |ẍ_b| +169 % vs
    passive). It equals PreviewLQR without preview, and lowers the hump's true-time mean
    and Q3 |ẍ_b| against passive (paper protocol, one road)."""
    from suspensionlab.controllers.lqr import ClippedLQR
    from suspensionlab.controllers.preview_lqr import PreviewLQR
    from suspensionlab.evaluation.runner import evaluate

    car = QuarterCar(force_max=2000.0)
    law = make_controller("lqr", vehicle=car)
    np.testing.assert_allclose(law.K, PreviewLQR(n_preview=0, force_max=2000.0).K_z,
                               rtol=1e-12)
    assert not np.allclose(law.K, ClippedLQR().K, rtol=0.05)   # not the continuous gain
    hump = {r.scenario.name: r.change for r in evaluate(law, "paper", 1, vehicle=car).results
            }["hump"]
    assert hump["mean_abs_a_b"] < -50.0 and hump["q3_abs_a_b"] < -50.0
