"""The batched step against solve_ivp, closed forms and the linear model."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from suspensionlab.roads import paper_iso_road
from suspensionlab.vehicle import (
    PAPER,
    QuarterCarParams,
    action_to_actuator,
    derivatives,
    frequency_response,
    state_space,
    step,
    suspension_force,
    tyre_force,
)

DT = 0.01


def _reference_rollout(x_r, k_a, c_a, params, dt):
    """solve_ivp (rtol 1e-10, atol 1e-12) on the same step-wise constant inputs."""
    y = np.array([x_r[0], x_r[0], 0.0, 0.0])
    states, accels = [y], []
    for k in range(len(k_a)):
        def f(_t, z, k=k):
            return derivatives(z, k_a[k], c_a[k], x_r[k], params)[0]
        accels.append(f(0.0, y)[2])
        sol = solve_ivp(f, (0.0, dt), y, method="RK45", rtol=1e-10, atol=1e-12)
        assert sol.success, f"the reference failed at step {k}: {sol.message}"
        y = sol.y[:, -1]
        states.append(y)
    return np.array(states), np.array(accels)


def _rollout(x_r, k_a, c_a, params, dt):
    s = np.array([[x_r[0], x_r[0], 0.0, 0.0]])
    states, accels = [s[0]], []
    for k in range(len(k_a)):
        s, a = step(s, k_a[k:k + 1], c_a[k:k + 1], x_r[k:k + 1], params, dt)
        states.append(s[0])
        accels.append(a[0])
    return np.array(states), np.array(accels)


def test_step_matches_solve_ivp_on_class_e_road_with_random_actions():
    """10 s at dt = 0.01 s, random piecewise-constant actions, the seed's class-E road
    (its roughest input: 40 cycles/m at 1 m/s, held per step). Tolerances from the issue:
    max |error| of x_b <= 1e-6 m and of ẍ_b <= 1e-4 m/s²."""
    rng = np.random.default_rng(42)
    road = paper_iso_road("E", rng)
    x_r = road.height[:1000]
    k_a, c_a = action_to_actuator(rng.uniform(-1, 1, (1000, 2)))
    ref_s, ref_a = _reference_rollout(x_r, k_a, c_a, PAPER, DT)
    s, a = _rollout(x_r, k_a, c_a, PAPER, DT)
    assert np.abs(ref_s[:, 0]).max() > 0.05        # the test road excites the car
    assert np.abs(s[:, 0] - ref_s[:, 0]).max() <= 1e-6
    assert np.abs(a - ref_a).max() <= 1e-4
    assert np.abs(s[:, :2] - ref_s[:, :2]).max() <= 1e-6    # both displacements [m]
    assert np.abs(s[:, 2:] - ref_s[:, 2:]).max() <= 1e-5    # both velocities [m/s]


def test_step_with_tyre_damping_and_road_velocity_matches_solve_ivp():
    params = QuarterCarParams(c_w=300.0)
    rng = np.random.default_rng(3)
    n = 200
    x_r = 0.02 * rng.standard_normal(n)
    v_r = 0.5 * rng.standard_normal(n)
    k_a, c_a = action_to_actuator(rng.uniform(-1, 1, (n, 2)), params)
    y = np.zeros(4)
    s = np.zeros((1, 4))
    for k in range(n):
        def f(_t, z, k=k):
            return derivatives(z, k_a[k], c_a[k], x_r[k], params, v_r[k])[0]
        sol = solve_ivp(f, (0, DT), y, rtol=1e-10, atol=1e-12)
        assert sol.success, f"the reference failed at step {k}: {sol.message}"
        y = sol.y[:, -1]
        s, _ = step(s, k_a[k], c_a[k], x_r[k:k + 1], params, DT, v_r=v_r[k:k + 1])
    # A rough white-noise input (0.02 m jumps every step): 1e-7 m, 1e-5 m/s.
    np.testing.assert_allclose(s[0, :2], y[:2], atol=1e-7)
    np.testing.assert_allclose(s[0, 2:], y[2:], atol=1e-5)


def test_step_is_pure_and_batched_equals_single():
    rng = np.random.default_rng(0)
    n = 700   # above the parallel-kernel threshold
    state = rng.standard_normal((n, 4)) * 0.01
    k_a, c_a = action_to_actuator(rng.uniform(-1, 1, (n, 2)))
    x_r = rng.standard_normal((n, 3)) * 0.01
    before = state.copy()
    s1, a1 = step(state, k_a, c_a, x_r, PAPER, DT)
    s2, a2 = step(state, k_a, c_a, x_r, PAPER, DT)
    np.testing.assert_array_equal(state, before)
    np.testing.assert_array_equal(s1, s2)
    np.testing.assert_array_equal(a1, a2)
    for i in (0, 17, n - 1):
        si, ai = step(state[i:i + 1], k_a[i], c_a[i], x_r[i:i + 1], PAPER, DT)
        np.testing.assert_array_equal(si[0], s1[i])
        assert ai[0] == a1[i]


@pytest.mark.parametrize("m, dense", [(1, False), (10, False), (3, True)])
def test_blocked_kernel_equals_the_per_car_kernel_to_the_bit(m, dense):
    """One parameter row runs the blocked (SIMD) kernel; n identical rows the per-car loop.
    A batch of 2.5 blocks, the road velocity felt (c_w > 0), both thread counts."""
    from dataclasses import replace

    from suspensionlab.vehicle import quarter_car as qc

    params = replace(PAPER, c_w=50.0)
    rng = np.random.default_rng(3)
    n = 2 * qc.BLOCK + qc.BLOCK // 2
    state = rng.standard_normal((n, 4)) * 0.01
    # the kernels' input type (`jit_cache.kernel_array`): C-contiguous, so that the kernels
    # called here are the ones `step` compiled, not a strided variant of their own
    k_a, c_a = map(np.ascontiguousarray, action_to_actuator(rng.uniform(-1, 1, (n, 2))))
    x_r = rng.standard_normal((n, m)) * 0.01
    v_r = rng.standard_normal((n, m)) * 0.1
    ref = step(state, k_a, c_a, x_r, qc.rows([params] * n), DT, v_r=v_r, dense=dense)
    table = qc.rows(params)
    for kernel in (qc._serial_blocked, qc._parallel_blocked):
        out, a_b = np.empty_like(state), np.empty(n)
        a_dense = np.empty((n, qc.dense_points(DT, m) if dense else 0))
        kernel(state, k_a, c_a, qc.NO_FORCE, x_r, v_r, table.p, table.nl, DT, out, a_b, a_dense)
        np.testing.assert_array_equal(out, ref[0])
        np.testing.assert_array_equal(a_b, ref[1])
        if dense:
            np.testing.assert_array_equal(a_dense, ref[2])


def test_acceleration_is_the_suspension_force_over_body_mass():
    state = np.array([[0.01, -0.02, 0.3, -0.1]])
    _, a_b = step(state, 1000.0, -200.0, 0.0, PAPER, DT)
    expected = (-(15000 + 1000) * 0.03 - (1500 - 200) * 0.4) / 450
    assert a_b[0] == pytest.approx(expected, rel=1e-14)
    assert suspension_force(state, 1000.0, -200.0, PAPER)[0] == pytest.approx(expected * 450)
    assert tyre_force(state, 0.01, PAPER)[0] == pytest.approx(150000 * 0.03)


def test_rest_on_flat_road_stays_at_rest():
    s = np.array([[0.05, 0.05, 0.0, 0.0]])
    for _ in range(100):
        s, a = step(s, 5000.0, 600.0, 0.05, PAPER, DT)
    np.testing.assert_allclose(s, [[0.05, 0.05, 0, 0]], atol=1e-15)


def test_bad_shapes_and_dt_raise():
    with pytest.raises(ValueError, match="state"):
        step(np.zeros((3, 3)), 0, 0, 0, PAPER, DT)
    with pytest.raises(ValueError, match="dt"):
        step(np.zeros((1, 4)), 0, 0, 0, PAPER, -0.01)


def _undamped_closed_form(p):
    """Exact undamped 2-DOF frequencies: roots in ω² of
    m_b m_w ω⁴ − (m_b (k_b + k_w) + m_w k_b) ω² + k_b k_w = 0 [Hz]."""
    w2 = np.roots([p.m_b * p.m_w, -(p.m_b * (p.k_b + p.k_w) + p.m_w * p.k_b), p.k_b * p.k_w])
    return np.sort(np.sqrt(w2)) / (2 * np.pi)


def test_state_space_modes():
    p = PAPER
    # Decoupled estimates: body on the series springs, wheel between both springs.
    body = np.sqrt(p.k_b * p.k_w / (p.k_b + p.k_w) / p.m_b) / (2 * np.pi)
    wheel = np.sqrt((p.k_b + p.k_w) / p.m_w) / (2 * np.pi)
    assert body == pytest.approx(0.876, abs=1e-3) and wheel == pytest.approx(9.637, abs=1e-3)
    # Undamped model: purely imaginary eigenvalues at the closed-form frequencies.
    A0, _, _, _ = state_space(QuarterCarParams(c_b=0.0, c_w=0.0, c_a_min=0.0))
    lam0 = np.linalg.eigvals(A0)
    assert np.abs(lam0.real).max() < 1e-9
    f0 = np.sort(np.abs(lam0.imag[lam0.imag > 0])) / (2 * np.pi)
    np.testing.assert_allclose(f0, _undamped_closed_form(p), rtol=1e-9)
    np.testing.assert_allclose(f0, [body, wheel], rtol=0.01)
    # With Table I damping the modes' natural frequencies |λ|/2π move by under 2 %.
    A, _, _, _ = state_space(p)
    lam = np.linalg.eigvals(A)
    fn = np.sort(np.abs(lam[lam.imag > 0])) / (2 * np.pi)
    np.testing.assert_allclose(fn, [body, wheel], rtol=0.02)


def _steady_amplitude(t, y, f):
    """Amplitude of the f [Hz] component by least squares on sin and cos."""
    M = np.stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones_like(t)], axis=1)
    c, *_ = np.linalg.lstsq(M, y, rcond=None)
    return float(np.hypot(c[0], c[1]))


def _sine_response(f, amplitude, substeps, duration=12.0, dt=DT):
    """Body acceleration and displacement under a road sine, over the last 4 s."""
    steps = int(round(duration / dt))
    t_fine = np.arange(steps * substeps) * dt / substeps
    x_r = amplitude * np.sin(2 * np.pi * f * t_fine).reshape(steps, substeps)
    s = np.zeros((1, 4))
    acc = np.empty(steps)
    x_b = np.empty(steps)
    for k in range(steps):
        x_b[k] = s[0, 0]
        s, a = step(s, 0.0, 0.0, x_r[k:k + 1], PAPER, dt)
        acc[k] = a[0]
    t = np.arange(steps) * dt
    keep = t >= duration - 4.0
    return t[keep], acc[keep], x_b[keep]


@pytest.mark.parametrize("f", [1.0, 5.0, 10.0])
def test_body_acceleration_amplitude_matches_transfer_function(f):
    """1 mm road sine: steady-state ẍ_b amplitude within 1 % of |C(jωI−A)⁻¹B + D|."""
    expected = abs(frequency_response(PAPER, [f])[0, 1, 0]) * 1e-3
    t, acc, _ = _sine_response(f, 1e-3, substeps=50)
    assert _steady_amplitude(t, acc, f) == pytest.approx(expected, rel=0.01)


def test_road_above_control_nyquist_does_not_alias_with_substeps():
    """A 99 Hz road sine sampled once per 0.01 s step folds to 1 Hz, near the body mode;
    with 20 road sub-steps the body response stays at the tiny linear-theory value."""
    f, amp = 99.0, 1e-3
    expected = abs(frequency_response(PAPER, [f])[0, 1, 0]) * amp
    t, acc, x_b = _sine_response(f, amp, substeps=20)
    _, aliased, x_b_aliased = _sine_response(f, amp, substeps=1)
    rms_fine = np.sqrt(np.mean((acc - acc.mean()) ** 2))
    # ZOH at 2 kHz passes 99 Hz with gain sinc(99/2000) ≈ 0.996: within 5 % of theory.
    assert rms_fine == pytest.approx(expected / np.sqrt(2), rel=0.05)
    # Held once per step the road is a 1 Hz sine: the body really moves at 1 Hz (millimetres);
    # with sub-steps its 1 Hz motion is under 1 % of that. (ẍ_b sampled at 100 Hz would alias
    # in the measurement itself, so the body displacement is the witness.)
    folded = _steady_amplitude(t, x_b_aliased, 1.0)
    assert folded > 5e-4
    assert _steady_amplitude(t, x_b, 1.0) < 0.01 * folded
    assert np.sqrt(np.mean((aliased - aliased.mean()) ** 2)) > 2 * rms_fine


def test_natural_frequencies_are_the_eigenvalues_of_the_passive_model():
    """Two damped modes, ascending, equal to |Im λ|/2π of A computed here by hand."""
    from suspensionlab.vehicle import natural_frequencies

    p = PAPER
    A = np.array([[0, 1, 0, 0],
                  [-p.k_b / p.m_b, -p.c_b / p.m_b, p.k_b / p.m_b, p.c_b / p.m_b],
                  [0, 0, 0, 1],
                  [p.k_b / p.m_w, p.c_b / p.m_w, -(p.k_b + p.k_w) / p.m_w,
                   -(p.c_b + p.c_w) / p.m_w]])
    lam = np.linalg.eigvals(A)
    ref = np.sort(np.abs(lam.imag[lam.imag > 0])) / (2 * np.pi)
    f = natural_frequencies(p)
    assert f.shape == (2,) and np.all(np.diff(f) > 0)
    np.testing.assert_allclose(f, ref, rtol=1e-12)
    assert 0.8 < f[0] < 1.0 and 9.0 < f[1] < 10.5        # body bounce and wheel hop [Hz]
