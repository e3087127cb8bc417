"""The nonlinear quarter car: the terms off are the linear model, the event-located RK4
against solve_ivp with events, a closed-form lift-off onset, energy after a drop."""

import dataclasses
import math

import numpy as np
import pytest

from nonlinear_reference import reference
from suspensionlab.common.validation import InputError
from suspensionlab.vehicle import quarter_car as qc
from suspensionlab.vehicle.linear import state_space
from suspensionlab.vehicle.model import QuarterCar
from suspensionlab.vehicle.nonlinear import OFF, STOPS_AND_LIFT_OFF, Nonlinearities
from suspensionlab.vehicle.params import PAPER, QuarterCarParams

ALL_ON = Nonlinearities(tyre_lift_off=True, bump_stop_gap=0.04, spring_k3=2e6,
                        damper_rebound_ratio=2.5)


def _with(nl: Nonlinearities) -> QuarterCarParams:
    return dataclasses.replace(PAPER, nonlinear=nl)


def _run(params, x_r, dt, s0=None):
    """States at the control instants (T + 1, 4) of the kernel, x_r (T, m), passive."""
    s = np.zeros((1, 4)) if s0 is None else np.asarray(s0, dtype=float).reshape(1, 4)
    out = [s[0]]
    for k in range(x_r.shape[0]):
        s, _ = qc.step(s, 0.0, 0.0, x_r[k:k + 1], params, dt)
        out.append(s[0])
    return np.array(out)


def test_defaults_are_off_and_all_off_terms_are_the_linear_model():
    assert not PAPER.nonlinear.active and PAPER.nonlinear == OFF
    assert STOPS_AND_LIFT_OFF.active
    rng = np.random.default_rng(0)
    z = rng.normal(0, 0.05, (50, 4))
    nl = OFF.kernel_row(PAPER.c_b, PAPER.static_tyre_load)
    lin = qc.derivative(*z.T, 16000.0, 1700.0, 300.0, 450.0, 45.0, 150000.0, 0.0)
    off = qc.derivative(*z.T, 16000.0, 1700.0, 300.0, 450.0, 45.0, 150000.0, 0.0, nl)
    np.testing.assert_allclose(np.array(off), np.array(lin), rtol=1e-14, atol=1e-12)
    # The kernel's nonlinear path with an all-off row follows the linear one to rounding.
    p = qc.rows(PAPER)
    forced = qc.Rows(p.p, nl[None, :])
    x_r = rng.normal(0, 0.02, (1, 10))
    a = qc.step(z[:8], 300.0, -100.0, np.repeat(x_r, 8, 0), PAPER, 0.01, dense=True)
    b = qc.step(z[:8], 300.0, -100.0, np.repeat(x_r, 8, 0), forced, 0.01, dense=True)
    for u, v in zip(a, b, strict=True):
        np.testing.assert_allclose(v, u, rtol=1e-12, atol=1e-13)


def _hump_and_pothole(T, m, dt):
    t = (np.arange(T * m) + 0.5) * dt / m
    x_r = np.where((t > 0.1) & (t < 0.3), 0.08 * np.sin(np.pi * (t - 0.1) / 0.2) ** 2, 0.0)
    return np.where((t > 0.8) & (t < 0.9), -0.06, x_r).reshape(T, m)


def test_event_located_rk4_matches_solve_ivp_with_events_across_every_switch():
    """An 8 cm hump then a 6 cm pothole at dt = 0.01 s, 10 road sub-steps (h = 1 ms):
    the wheel lifts off and lands, both bump stops (4 cm gap) engage, the asymmetric
    damper reverses many times. Reference: solve_ivp DOP853 at rtol 1e-12 on the
    mode-switched equations, restarted at each kink. Tolerances: 2e-7 m in x_b, 1e-6 m,
    1e-4 m/s
    (measured 2.7e-8 / 3.1e-7 m, 2.7e-6 / 3.0e-5 m/s for body / wheel)."""
    dt, T, m = 0.01, 100, 10
    p = _with(ALL_ON)
    x_r = _hump_and_pothole(T, m, dt)
    ref, flips = reference(p, np.zeros(4), x_r, dt)
    assert (flips >= 1).all(), flips                   # every kind of kink was crossed
    s = _run(p, x_r, dt)
    assert np.abs(s[:, 0] - ref[:, 0]).max() <= 2e-7     # plain RK4 (no cuts): 9.5e-7 m
    assert np.abs(s[:, :2] - ref[:, :2]).max() <= 1e-6
    assert np.abs(s[:, 2:] - ref[:, 2:]).max() <= 1e-4
    lin = _run(PAPER, x_r, dt)                          # the terms matter at this scale
    assert np.abs(lin[:, 1] - ref[:, 1]).max() > 1e-2


def test_lift_off_onset_on_a_slow_sine_follows_the_linear_solution():
    """A 3 Hz sine road, the car started on its linear steady state: the dynamic tyre
    force is |Z|·sin(ωt + φ), closed form, and the wheel must leave the road where it
    first reaches −W, at ωt* + φ = π + asin(W/|Z|) (mod 2π). |Z| = 1.25·W. Residual of
    the onset time <= 1e-6 s (control step 1e-4 s, onset by linear interpolation)."""
    p = _with(Nonlinearities(tyre_lift_off=True))
    W = p.static_tyre_load
    A_ss, B, _, _ = state_space(p)                     # x = [x_b, ẋ_b, x_w, ẋ_w]
    f = 3.0
    w = 2 * math.pi * f
    X = np.linalg.solve(1j * w * np.eye(4) - A_ss, B[:, 0])      # per unit road amplitude
    Z1 = p.k_w * (1.0 - X[2])                                    # tyre force per unit road
    amp = 1.25 * W / abs(Z1)
    phi = np.angle(Z1)
    theta = math.pi + math.asin(W / (abs(Z1) * amp))
    t_star = ((theta - phi) % (2 * math.pi)) / w
    dt, m = 1e-4, 1
    T = int((t_star + 0.02) / dt)
    t_mid = (np.arange(T) + 0.5) * dt
    x_r = (amp * np.sin(w * t_mid)).reshape(T, m)
    Xs = amp * X
    s0 = [Xs[0].imag, Xs[2].imag, Xs[1].imag, Xs[3].imag]        # Im(X e^{iωt}) at t = 0
    s = _run(p, x_r, dt, s0)
    t = np.arange(T + 1) * dt
    g = W + p.k_w * (amp * np.sin(w * t) - s[:, 1])              # total tyre force
    closed = W + abs(Z1) * amp * np.sin(w * t + phi)
    before = t < t_star
    assert np.abs(g[before] - closed[before]).max() <= 1e-3 * W   # linear until onset
    k = int(np.flatnonzero(g < 0)[0])
    t_on = t[k - 1] + dt * g[k - 1] / (g[k - 1] - g[k])
    assert abs(t_on - t_star) <= 1e-6
    # In the air: the tyre output is −W and the lift-off flag is up; the linear tyre pulls.
    car = QuarterCar(p)
    out = car.outputs(s[k + 5:k + 6], np.zeros((1, 2)), x_r[k + 5:k + 6], None)
    assert out["tyre_force"][0] == -W and out["lift_off"][0] == 1.0
    lin = _run(PAPER, x_r, dt, s0)
    assert (PAPER.static_tyre_load + p.k_w * (amp * np.sin(w * t) - lin[:, 1])).min() < -0.1 * W


def _energy(p: QuarterCarParams, s):
    """Total mechanical energy [J] about the static equilibrium, road at 0: kinetic +
    springs (main, progressive, stops) + the unilateral tyre (gravity in the air)."""
    nl = p.nonlinear
    d = s[:, 0] - s[:, 1]
    gap = nl.bump_stop_gap
    e = np.maximum(d - gap, 0) + np.minimum(d + gap, 0)
    W, kw = p.static_tyre_load, p.k_w
    delta = -s[:, 1]                                   # tyre compression x_r − x_w
    tyre = np.where(kw * delta >= -W, 0.5 * kw * delta**2, 0.5 * W**2 / kw + W * (-delta - W / kw))
    return (0.5 * p.m_b * s[:, 2] ** 2 + 0.5 * p.m_w * s[:, 3] ** 2 + 0.5 * p.k_b * d**2
            + 0.25 * nl.spring_k3 * d**4 + 0.5 * nl.bump_stop_k * e**2
            + 0.25 * nl.bump_stop_k3 * e**4 + tyre)


def test_energy_never_increases_after_a_drop_with_every_term_on():
    """Passive, flat road, dropped from 0.3 m: the wheel falls, lands, bounces off, hits
    both stops; the total energy may only decrease (to 1e-9 of the initial energy per
    sample: RK4 is not exactly dissipative), and it does decrease."""
    p = _with(ALL_ON)
    dt, T, m = 0.01, 300, 10
    s = _run(p, np.zeros((T, m)), dt, [0.3, 0.3, 0.0, 0.0])
    E = _energy(p, s)
    assert (s[:, 1] > p.static_tyre_load / p.k_w).any()                  # it flew
    assert (np.abs(s[:, 0] - s[:, 1]) > ALL_ON.bump_stop_gap).any()        # hit a stop
    assert np.diff(E).max() <= 1e-9 * E[0]
    assert E[-1] < 0.05 * E[0]


def test_bump_stop_and_outputs():
    car = QuarterCar(_with(Nonlinearities(bump_stop_gap=0.05)))
    s = np.array([[0.07, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [-0.06, 0.0, 0.0, 0.0]])
    out = car.outputs(s, np.zeros((3, 2)), np.zeros((3, 1)), None)
    e = np.array([0.02, 0.0, -0.01])
    expected = -PAPER.k_b * s[:, 0] - (1e5 * e + 1e9 * e**3)
    np.testing.assert_allclose(out["suspension_force"], expected, rtol=1e-13)
    assert out["bump_stop"].tolist() == [1.0, 0.0, 1.0]
    assert out["lift_off"].tolist() == [0.0, 0.0, 0.0]
    assert "lift_off" not in QuarterCar().outputs(s, np.zeros((3, 2)), np.zeros((3, 1)), None)
    assert set(car.output_units) == set(QuarterCar().output_units) | {"lift_off", "bump_stop"}


def test_damper_asymmetry_keeps_the_mean_and_the_ratio():
    nl = Nonlinearities(damper_rebound_ratio=3.0)
    c_r, c_c = nl.damping(1500.0)
    assert c_r / c_c == pytest.approx(3.0) and (c_r + c_c) / 2 == pytest.approx(1500.0)
    p = _with(nl)
    s = np.array([[0.0, 0.0, 0.1, 0.0], [0.0, 0.0, -0.1, 0.0]])
    f = qc.suspension_force(s, 0.0, 0.0, p)
    np.testing.assert_allclose(f, [-c_r * 0.1, c_c * 0.1], rtol=1e-13)


@pytest.mark.parametrize("kwargs, field", [
    ({"bump_stop_gap": 0.0}, "bump_stop_gap"), ({"bump_stop_gap": -0.1}, "bump_stop_gap"),
    ({"bump_stop_k": -1.0}, "bump_stop_k"), ({"spring_k3": math.nan}, "spring_k3"),
    ({"damper_rebound_ratio": 0.0}, "damper_rebound_ratio"),
    ({"tyre_lift_off": "yes"}, "tyre_lift_off"),
    ({"bump_stop_gap": 0.05, "bump_stop_k": 0.0, "bump_stop_k3": 0.0}, "bump_stop_k"),
])
def test_bad_nonlinear_values_name_the_field(kwargs, field):
    with pytest.raises(InputError, match=field):
        Nonlinearities(**kwargs)


def test_params_take_a_mapping_and_reject_unknown_keys():
    p = QuarterCarParams(nonlinear={"tyre_lift_off": True, "bump_stop_gap": 0.1})
    assert p.nonlinear == Nonlinearities(tyre_lift_off=True, bump_stop_gap=0.1)
    with pytest.raises(InputError, match="nonlinear"):
        QuarterCarParams(nonlinear={"lift": True})
    with pytest.raises(InputError, match="nonlinear"):
        QuarterCarParams(nonlinear=3)


def test_the_oracle_refuses_the_nonlinear_plant():
    pytest.importorskip("torch")
    from suspensionlab.agents.oracle.dynamics import forward_np

    z = np.zeros((1, 3))
    with pytest.raises(InputError, match="linear plant"):
        forward_np(z, z, np.zeros((1, 3, 1)), np.zeros((1, 4)), _with(STOPS_AND_LIFT_OFF), 0.01)
