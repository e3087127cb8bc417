"""The half and full car's plant features (issue 11): the nonlinear terms per corner, the
parameter spread per car and the force actuator per corner, through the general kernels.

References: solve_ivp with events on mode-switched equations written in the test helper
(`car_nonlinear_reference`), the exact reductions of the half-car issue with the
nonlinear terms on, and the nominal kernel (the general one with every feature off is it
bit for bit)."""

import dataclasses

import numpy as np
import pytest

from car_nonlinear_reference import reference
from suspensionlab.common.validation import InputError
from suspensionlab.vehicle import car_general, full_car, half_car
from suspensionlab.vehicle import quarter_car as qc
from suspensionlab.vehicle.corner_car import FullCar, HalfCar
from suspensionlab.vehicle.nonlinear import Nonlinearities
from suspensionlab.vehicle.params import PAPER
from suspensionlab.vehicle.spread import ParameterSpread

ALL_ON = Nonlinearities(tyre_lift_off=True, bump_stop_gap=0.04, spring_k3=2e6,
                        damper_rebound_ratio=2.5)
SMOOTH = Nonlinearities(spring_k3=2e6)
"""A term without kinks (no event cuts): the reductions hold to rounding."""


def _roads(T, m, dt, C, left_only=False):
    """A 9 cm hump then a 10 cm pothole (x_r (T, C, m)); the rear 0.05 s later; with
    `left_only` the right wheels see a flat road (roll)."""
    t = (np.arange(T * m) + 0.5) * dt / m

    def profile(t0):
        x = np.where((t > 0.1 + t0) & (t < 0.3 + t0),
                     0.09 * np.sin(np.pi * (t - 0.1 - t0) / 0.2) ** 2, 0.0)
        return np.where((t > 0.6 + t0) & (t < 0.7 + t0), -0.10, x).reshape(T, m)

    front, rear = profile(0.0), profile(0.05)
    if C == 2:
        return np.stack([front, rear], axis=1)
    flat = np.zeros_like(front)
    right = (flat, flat) if left_only else (front, rear)
    return np.stack([front, right[0], rear, right[1]], axis=1)


def _run(model, x_r, dt, setting, rows=None):
    """States at the control instants (T + 1, S), the setting held; one car."""
    s = model.initial_state(np.zeros((1, model.n_corners)))
    out = [s[0]]
    for k in range(x_r.shape[0]):
        s = model.step(s, setting[None, :], x_r[k:k + 1], None, dt, rows=rows)
        out.append(s[0])
    return np.array(out)


def test_every_feature_off_is_the_nominal_kernel_bit_for_bit():
    rng = np.random.default_rng(0)
    for model in (HalfCar(), FullCar()):
        n, C = 70, model.n_corners                      # two blocks, the second partial
        s = rng.normal(0, 0.02, (n, model.n_states))
        setting = model.actuator(rng.uniform(-1, 1, (n, model.n_actuators)))
        x, v = rng.normal(0, 0.02, (n, C, 4)), rng.normal(0, 0.2, (n, C, 4))
        a, da = model.step_dense(s, setting, x, v, 0.01)
        table = car_general.rows([model.params] * n)      # per-car rows, all nominal
        b, db = model.step_dense(s, setting, x, v, 0.01, rows=table)
        assert np.array_equal(a, b)
        for key in da:
            assert np.array_equal(da[key], db[key]), key
        o1 = model.outputs(s, setting, x[:, :, 0], v[:, :, 0])
        o2 = model.outputs(s, setting, x[:, :, 0], v[:, :, 0], rows=table)
        for key in o1:
            assert np.array_equal(o1[key], o2[key]), key


@pytest.mark.parametrize("vehicle", ["half", "full"])
def test_event_cut_rk4_matches_solve_ivp_with_events_on_every_corner(vehicle):
    """A hump and a pothole at dt = 0.01 s, 10 sub-steps (h = 1 ms), a held setting (and
    on the full car a held force per corner and a hump on the left only): wheels lift off
    and land, both stops engage, the damper reverses. Tolerances 1e-6 m, 1e-4 m/s
    (measured: half 6.4e-8 m / 7.3e-6 m/s, full 7.7e-8 m / 7.8e-6 m/s)."""
    dt, T, m = 0.01, 70 if vehicle == "half" else 50, 10
    if vehicle == "half":
        p = dataclasses.replace(half_car.COMMONROAD, nonlinear=ALL_ON)
        model, c_a, k_a, u = HalfCar(p), np.array([300.0, -200.0]), np.array([1000., 0.]), None
        setting = np.array([300.0, 1000.0, -200.0, 0.0])
    else:
        p = dataclasses.replace(full_car.COMMONROAD, nonlinear=ALL_ON)
        u = np.array([300.0, -200.0, 100.0, 0.0])
        model, c_a, k_a, setting = FullCar(p, force_max=2000.0), 0.0, 0.0, u
    x_r = _roads(T, m, dt, model.n_corners, left_only=vehicle == "full")
    ref, flips = reference(p, np.zeros(model.n_states), x_r, dt, c_a=c_a, k_a=k_a, u=u)
    assert (flips >= 1).all(), flips                   # every kind of kink was crossed
    s = _run(model, x_r, dt, setting)
    S2 = model.n_states // 2
    err_x, err_v = np.abs(s[:, :S2] - ref[:, :S2]).max(), np.abs(s[:, S2:] - ref[:, S2:]).max()
    print(vehicle, "errors", err_x, err_v)
    assert err_x <= 1e-6 and err_v <= 1e-4
    nominal = type(model)(dataclasses.replace(p, nonlinear=Nonlinearities()),
                          force_max=model.force_max)
    assert np.abs(_run(nominal, x_r, dt, setting)[:, :S2] - ref[:, :S2]).max() > 1e-3


def _quarter(axle_mass, nl):
    return dataclasses.replace(PAPER, m_b=axle_mass, nonlinear=nl)


@pytest.mark.parametrize("nl, tol", [(SMOOTH, 1e-9), (ALL_ON, 1e-8)])
def test_half_car_at_dynamic_index_one_is_two_nonlinear_quarter_cars(nl, tol):
    """half_car.SEED (I_y = m_s·a·b) with the terms on against two quarter cars of 450 kg
    with the same terms. Without kinks the arithmetic is the same (measured 5.6e-17 m;
    tolerance 1e-9 m); with kinks each car's steps are cut at either axle's kinks, so they
    agree to the integration's accuracy (measured 2.3e-9 m; tolerance 1e-8 m)."""
    dt, T, m = 0.01, 70, 10
    hc = HalfCar(dataclasses.replace(half_car.SEED, nonlinear=nl))
    x_r = _roads(T, m, dt, 2)
    setting = np.array([200.0, 500.0, -300.0, 2000.0])
    s = _run(hc, x_r, dt, setting)
    for c in range(2):
        q = _quarter(450.0, nl)
        z = np.zeros((1, 4))
        out = [z[0]]
        for k in range(T):
            z, _ = qc.step(z, setting[2 * c + 1], setting[2 * c], x_r[k:k + 1, c], q, dt)
            out.append(z[0])
        z = np.array(out)
        lever = -1.25 if c == 0 else 1.25              # z − aθ, z + bθ (ISO 8855 pitch)
        body = s[:, 0] + lever * s[:, 1]
        body_v = s[:, 4] + lever * s[:, 5]
        err = max(np.abs(body - z[:, 0]).max(), np.abs(s[:, 2 + c] - z[:, 1]).max())
        print("dynamic index 1, axle", c, "residual", err)
        assert err <= tol
        assert np.abs(body_v - z[:, 2]).max() <= 100 * tol


def test_full_car_on_equal_tracks_has_zero_roll_and_is_the_summed_half_car():
    """The terms on, left and right roads equal: roll and roll rate stay exactly 0, and
    heave, pitch and the wheels equal the half car with each axle's two corners summed
    (masses, springs, dampers, tyres, the stops' and the progressive spring's
    stiffnesses, the static loads), to 1e-9 m."""
    dt, T, m = 0.01, 70, 10
    fc = FullCar(dataclasses.replace(full_car.SEED, nonlinear=ALL_ON))
    x_r = _roads(T, m, dt, 4)
    setting = np.array([200.0, 500.0, 200.0, 500.0, -300.0, 2000.0, -300.0, 2000.0])
    s = _run(fc, x_r, dt, setting)
    assert np.abs(s[:, [2, 9]]).max() == 0.0             # φ and φ̇
    nl2 = dataclasses.replace(ALL_ON, bump_stop_k=2 * ALL_ON.bump_stop_k,
                              bump_stop_k3=2 * ALL_ON.bump_stop_k3,
                              spring_k3=2 * ALL_ON.spring_k3)
    hp = dataclasses.replace(half_car.SEED, m_s=1800.0, I_y=1800.0 * 1.25**2, m_wf=90.0,
                             m_wr=90.0, k_sf=3e4, k_sr=3e4, c_sf=3000.0, c_sr=3000.0,
                             k_tf=3e5, k_tr=3e5, k_a_min=2 * PAPER.k_a_min,
                             k_a_max=2 * PAPER.k_a_max, c_a_min=2 * PAPER.c_a_min,
                             c_a_max=2 * PAPER.c_a_max, nonlinear=nl2)
    h = _run(HalfCar(hp), x_r[:, ::2], dt, 2 * setting[[0, 1, 4, 5]])
    np.testing.assert_allclose(s[:, [0, 1, 3, 5]], h[:, [0, 1, 2, 3]], rtol=0, atol=1e-9)
    np.testing.assert_allclose(s[:, [7, 8, 10, 12]], h[:, [4, 5, 6, 7]], rtol=0, atol=1e-7)


def test_outputs_flag_lift_off_and_bump_stop_per_corner():
    model = FullCar(dataclasses.replace(full_car.COMMONROAD, nonlinear=ALL_ON))
    s = np.zeros((2, model.n_states))
    s[0, 3] = -0.05                  # fl wheel 5 cm down (tyre pressed): its stop engaged
    s[1, 4] = 0.10                   # fr wheel 10 cm up off a flat road: the tyre would pull
    out = model.outputs(s, model.actuator(np.zeros((2, 8))), np.zeros((2, 4)), None)
    assert out["bump_stop"].tolist() == [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]
    assert out["lift_off"].tolist() == [[0.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]
    W = model.static_tyre_load
    assert out["tyre_force"][1, 1] == -W[1]             # the unilateral tyre: never below −W
    assert {"lift_off", "bump_stop"} <= set(model.output_units)
    assert "lift_off" not in FullCar().output_units


def test_force_actuator_per_corner_and_its_bad_values():
    model = HalfCar(force_max=1500.0)
    assert model.n_actuators == 2 and model.actuator_names == ("u_f", "u_r")
    u = model.actuator(np.array([[0.5, -3.0]]))
    assert u.tolist() == [[750.0, -1500.0]]
    np.testing.assert_array_equal(model.action(u), [[0.5, -1.0]])
    s = np.zeros((1, 8))
    s[0, 4] = 0.1                                        # heave rate: ḋ = 0.1 m/s
    out = model.outputs(s, u, np.zeros((1, 2)), None)
    np.testing.assert_array_equal(out["actuator_force"], u)
    np.testing.assert_allclose(out["actuator_power"], u * 0.1, rtol=1e-15)
    assert "u" in out and "c_a" not in out
    for bad in (0.0, -1.0, float("inf"), True):
        with pytest.raises(InputError, match="force_max"):
            HalfCar(force_max=bad)


def test_spread_draws_a_whole_car_and_the_kernel_steps_each_drawn_car():
    """One draw per car: m_s, I_y, I_x by the payload factor, every tyre and damper by
    theirs; stepping per-car rows equals stepping each drawn car alone, bit for bit."""
    spread = ParameterSpread(payload=0.3, tyre=0.15, damper_wear=0.4)
    rng = np.random.default_rng(3)
    base = full_car.COMMONROAD
    cars = [spread.draw(base, rng) for _ in range(3)]
    for p in cars:
        f = p.m_s / base.m_s
        assert 0.7 <= f <= 1.3 and p.I_y / base.I_y == pytest.approx(f, rel=1e-15)
        assert p.I_x / base.I_x == pytest.approx(f, rel=1e-15)
        assert p.k_tf / base.k_tf == pytest.approx(p.k_tr / base.k_tr, rel=1e-15)
        assert p.c_sf / base.c_sf == pytest.approx(p.c_sr / base.c_sr, rel=1e-15)
    model = FullCar(base)
    table = model.param_rows(cars)
    s = np.zeros((3, 14))
    x = np.full((3, 4, 3), 0.02)
    setting = model.actuator(np.full((3, 8), 0.3))
    together = model.step(s, setting, x, None, 0.01, rows=table)
    for i, p in enumerate(cars):
        alone = FullCar(p).step(s[i:i + 1], setting[i:i + 1], x[i:i + 1], None, 0.01)
        assert np.array_equal(together[i:i + 1], alone)
    with pytest.raises(InputError, match="spread.damper_wear"):
        ParameterSpread(damper_wear=1.0).check(half_car.COMMONROAD)
