"""The linear model read off each vehicle's derivative against one derived here by hand.

The reference matrices come from the models' documented equations, written out in this
file (not from the code's equations): the quarter car's 2-DOF equations of the seed
(PAPER_NOTES: suspension force F = −(k_b + k_a)(x_b − x_w) − (c_b + c_a)(ẋ_b − ẋ_w) on the
body, −F on the wheel, the tyre adding k_w(x_r − x_w) + c_w(ẋ_r − ẋ_w)); the half car's
heave and pitch with a spring and damper per axle; the full car's heave, pitch and roll
from its energy (a spring and damper per corner, the tyres, two anti-roll bars); both in
ISO 8855's signs (pitch positive nose down, roll positive right side down: a body point x
ahead and y to the left moves by z − x·θ + y·φ). Every parameter is distinct and nonzero
(tyre damping and anti-roll bars included), so a wrong sign or a swapped term in a
derivative changes an entry. Tolerance 1e-12 relative to the matrix's largest entry
(measured: at most 1.2e-15)."""

import dataclasses

import numpy as np
import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.vehicle import full_car, half_car
from suspensionlab.vehicle.corner_car import FullCar, HalfCar
from suspensionlab.vehicle.linear import (
    frequency_response,
    linear_plant,
    read_linear,
    state_space,
)
from suspensionlab.vehicle.model import QuarterCar
from suspensionlab.vehicle.nonlinear import Nonlinearities
from suspensionlab.vehicle.params import QuarterCarParams

QUARTER = QuarterCarParams(m_b=420.0, m_w=48.0, k_b=17000.0, c_b=1350.0, k_w=160000.0,
                           c_w=210.0)
HALF = dataclasses.replace(
    half_car.COMMONROAD, m_s=1200.0, I_y=1500.0, a=1.1, b=1.4, m_wf=70.0, m_wr=60.0,
    k_sf=4.2e4, k_sr=3.6e4, c_sf=2.9e3, c_sr=2.5e3, k_tf=3.8e5, k_tr=3.5e5, c_tf=300.0,
    c_tr=250.0)
FULL = dataclasses.replace(
    full_car.COMMONROAD, m_s=1300.0, I_y=1700.0, I_x=450.0, a=1.05, b=1.45, t_f=1.5,
    t_r=1.42, m_wf=35.0, m_wr=30.0, k_sf=2.3e4, k_sr=2.0e4, c_sf=1.6e3, c_sr=1.3e3,
    k_tf=1.9e5, k_tr=1.8e5, c_tf=150.0, c_tr=120.0, k_arb_f=1.2e4, k_arb_r=6.0e3)


def _close(read, hand):
    hand = np.asarray(hand, dtype=np.float64)
    np.testing.assert_allclose(read, hand, rtol=1e-12, atol=1e-12 * np.abs(hand).max())


# --- the quarter car ----------------------------------------------------------------------


def _quarter_by_hand(p, K, C):
    """(A, B_road, B_force) of the 2-DOF equations in the step's order [x_b, x_w, ẋ_b, ẋ_w]:
    m_b ẍ_b = F + u, m_w ẍ_w = −F − u + f_r − k_w x_w − c_w ẋ_w,
    F = −K(x_b − x_w) − C(ẋ_b − ẋ_w), f_r = k_w x_r + c_w ẋ_r."""
    m_b, m_w, k_w, c_w = p.m_b, p.m_w, p.k_w, p.c_w
    A = np.array([
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [-K / m_b, K / m_b, -C / m_b, C / m_b],
        [K / m_w, -(K + k_w) / m_w, C / m_w, -(C + c_w) / m_w],
    ])
    B_road = np.array([[0.0], [0.0], [0.0], [1.0 / m_w]])
    B_force = np.array([[0.0], [0.0], [1.0 / m_b], [-1.0 / m_w]])
    return A, B_road, B_force


def test_quarter_car_read_off_its_derivative_is_the_seeds_two_dof_model():
    p = QUARTER
    lin = linear_plant(p)
    A, B_road, B_force = _quarter_by_hand(p, p.k_b, p.c_b)
    assert lin.state_names == ("x_b", "x_w", "v_b", "v_w") and lin.heave == 2
    _close(lin.A, A)
    _close(lin.B_road, B_road)
    _close(lin.B_force, B_force)
    _close(lin.B_x_r, B_road * p.k_w)
    _close(lin.B_v_r, B_road * p.c_w)
    _close(lin.A0, _quarter_by_hand(p, 0.0, 0.0)[0])
    A0 = _quarter_by_hand(p, 0.0, 0.0)[0]                 # ∂A/∂K, ∂A/∂C: A is affine in K, C
    _close(lin.AK[0], (_quarter_by_hand(p, p.k_b, 0.0)[0] - A0) / p.k_b)
    _close(lin.AC[0], (_quarter_by_hand(p, 0.0, p.c_b)[0] - A0) / p.c_b)
    _close(lin.deflection, [[1.0, -1.0, 0.0, 0.0]])
    _close(lin.A_at([2.0e4], [900.0]), _quarter_by_hand(p, 2.0e4, 900.0)[0])
    # (A, B, C, D): u = [x_r, f_a], y = [x_b − x_w, ẍ_b], the vehicle's `linear_model`.
    B = np.hstack([B_road * p.k_w, B_force])
    Cm = np.vstack([[1.0, -1.0, 0.0, 0.0], A[2]])
    D = np.array([[0.0, 0.0], [0.0, 1.0 / p.m_b]])
    for got, want in zip(QuarterCar(p).linear_model(), (A, B, Cm, D), strict=True):
        _close(got, want)


def test_state_space_is_the_seeds_section_ii_model_in_its_state_order():
    """x = [x_b, ẋ_b, x_w, ẋ_w], U = [x_r, f_a], y = [x_b − x_w, ẍ_b]; the tyre input with
    the physical sign +k_w/m_w (the seed prints −k_w/m_w)."""
    p = QUARTER
    m_b, m_w, k_b, c_b, k_w, c_w = p.m_b, p.m_w, p.k_b, p.c_b, p.k_w, p.c_w
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-k_b / m_b, -c_b / m_b, k_b / m_b, c_b / m_b],
                  [0.0, 0.0, 0.0, 1.0],
                  [k_b / m_w, c_b / m_w, -(k_b + k_w) / m_w, -(c_b + c_w) / m_w]])
    B = np.array([[0.0, 0.0], [0.0, 1.0 / m_b], [0.0, 0.0], [k_w / m_w, -1.0 / m_w]])
    C = np.array([[1.0, 0.0, -1.0, 0.0], A[1]])
    D = np.array([[0.0, 0.0], [0.0, 1.0 / m_b]])
    for got, want in zip(state_space(p), (A, B, C, D), strict=True):
        _close(got, want)


def test_frequency_response_is_the_two_dof_transfer_function_with_tyre_damping():
    """At each ω: (−ω²m_b + Z_b)X_b − Z_b X_w = F, −Z_b X_b + (−ω²m_w + Z_b + Z_w)X_w =
    Z_w X_r − F, Z_b = k_b + jωc_b, Z_w = k_w + jωc_w; y = [X_b − X_w, −ω²X_b]."""
    p = QUARTER
    f = np.array([0.3, 1.0, 4.0, 9.5, 30.0])
    H = frequency_response(p, f)
    assert H.shape == (5, 2, 2)
    for k, fk in enumerate(f):
        w = 2 * np.pi * fk
        Zb, Zw = p.k_b + 1j * w * p.c_b, p.k_w + 1j * w * p.c_w
        M = np.array([[-w * w * p.m_b + Zb, -Zb], [-Zb, -w * w * p.m_w + Zb + Zw]])
        for col, rhs in ((0, [0.0, Zw]), (1, [1.0, -1.0])):          # x_r, then f_a
            Xb, Xw = np.linalg.solve(M, np.array(rhs, dtype=complex))
            np.testing.assert_allclose(H[k, :, col], [Xb - Xw, -w * w * Xb], rtol=1e-10)


# --- the half car -------------------------------------------------------------------------


def _half_by_hand(p, kf, kr, cf, cr):
    """(A, B_road, B_force) of the half car, state [z, θ, z_wf, z_wr, ż, θ̇, ż_wf, ż_wr]:
    F_f = −kf(z − aθ − z_wf) − cf(ż − aθ̇ − ż_wf) + u_f, F_r = −kr(z + bθ − z_wr) − … + u_r
    (ISO 8855 pitch, nose down positive), m_s z̈ = F_f + F_r, I_y θ̈ = −a F_f + b F_r,
    m_w z̈_w = −F + k_t(x_r − z_w) + c_t(ẋ_r − ż_w) per axle."""
    a, b, m, I = p.a, p.b, p.m_s, p.I_y
    mf, mr, ktf, ktr, ctf, ctr = p.m_wf, p.m_wr, p.k_tf, p.k_tr, p.c_tf, p.c_tr

    def block(kf, kr, ktf, ktr):         # the force rows per unit position (or velocity)
        return np.array([
            [-(kf + kr) / m, (a * kf - b * kr) / m, kf / m, kr / m],
            [(a * kf - b * kr) / I, -(a * a * kf + b * b * kr) / I, -a * kf / I, b * kr / I],
            [kf / mf, -a * kf / mf, -(kf + ktf) / mf, 0.0],
            [kr / mr, b * kr / mr, 0.0, -(kr + ktr) / mr],
        ])

    A = np.zeros((8, 8))
    A[:4, 4:] = np.eye(4)
    A[4:, :4] = block(kf, kr, ktf, ktr)
    A[4:, 4:] = block(cf, cr, ctf, ctr)
    B_road = np.zeros((8, 2))
    B_road[6, 0], B_road[7, 1] = 1.0 / mf, 1.0 / mr
    B_force = np.zeros((8, 2))
    B_force[4:, 0] = [1.0 / m, -a / I, -1.0 / mf, 0.0]
    B_force[4:, 1] = [1.0 / m, b / I, 0.0, -1.0 / mr]
    return A, B_road, B_force


def test_half_car_read_off_its_derivative_is_the_heave_pitch_model():
    p = HALF
    lin = linear_plant(HalfCar(p))
    A, B_road, B_force = _half_by_hand(p, p.k_sf, p.k_sr, p.c_sf, p.c_sr)
    assert lin.heave == 4
    _close(lin.A, A)
    _close(lin.B_road, B_road)
    _close(lin.B_force, B_force)
    _close(lin.B_x_r, B_road * [p.k_tf, p.k_tr])
    _close(lin.B_v_r, B_road * [p.c_tf, p.c_tr])
    A0 = _half_by_hand(p, 0.0, 0.0, 0.0, 0.0)[0]
    _close(lin.A0, A0)
    for c, unit in enumerate(np.eye(2)):
        k, d = (p.k_sf, p.c_sf) if c == 0 else (p.k_sr, p.c_sr)
        _close(lin.AK[c], (_half_by_hand(p, *(k * unit), 0.0, 0.0)[0] - A0) / k)
        _close(lin.AC[c], (_half_by_hand(p, 0.0, 0.0, *(d * unit))[0] - A0) / d)
    _close(lin.deflection, [[1.0, -p.a, -1.0, 0.0, 0, 0, 0, 0],
                            [1.0, p.b, 0.0, -1.0, 0, 0, 0, 0]])
    Am, B, Cm, D = HalfCar(p).linear_model()
    _close(Am, A)
    _close(B, np.hstack([B_road * [p.k_tf, p.k_tr], B_force]))
    _close(Cm, np.vstack([lin.deflection, A[4]]))
    _close(D[2], np.hstack([[0.0, 0.0], B_force[4]]))


# --- the full car -------------------------------------------------------------------------


def _full_by_hand(p, k, c):
    """(A, B_road, B_force) of the full car from its energy, state [z, θ, φ, z_w (fl, fr,
    rl, rr), rates]: with q = [z, θ, φ, z_w] and corner c at (x_c, y_c) = (a, ±t_f/2),
    (−b, ±t_r/2), its deflection d_c = g_c·q, g_c = (1, −x_c, y_c, −e_c) (ISO 8855); potential
    ½Σ k_c d_c² + ½Σ k_t,c z_w,c² + ½k_arb,f (d_fl − d_fr)² + ½k_arb,r (d_rl − d_rr)²,
    dissipation ½Σ c_c ḋ_c² + ½Σ c_t,c ż_w,c²; a force u_c does work u_c·d_c, the road force
    f_r,c work f_r,c·z_w,c. M q̈ = −K q − C q̇ + Σ g_c u_c + Σ e_c f_r,c."""
    x = [p.a, p.a, -p.b, -p.b]
    y = [p.t_f / 2, -p.t_f / 2, p.t_r / 2, -p.t_r / 2]
    kt = [p.k_tf, p.k_tf, p.k_tr, p.k_tr]
    ct = [p.c_tf, p.c_tf, p.c_tr, p.c_tr]
    g = [np.r_[1.0, -x[i], y[i], -np.eye(4)[i]] for i in range(4)]
    w = [np.r_[0.0, 0.0, 0.0, np.eye(4)[i]] for i in range(4)]
    K = sum(k[i] * np.outer(g[i], g[i]) + kt[i] * np.outer(w[i], w[i]) for i in range(4))
    K = K + p.k_arb_f * np.outer(g[0] - g[1], g[0] - g[1])
    K = K + p.k_arb_r * np.outer(g[2] - g[3], g[2] - g[3])
    C = sum(c[i] * np.outer(g[i], g[i]) + ct[i] * np.outer(w[i], w[i]) for i in range(4))
    Minv = np.diag(1.0 / np.r_[p.m_s, p.I_y, p.I_x, p.m_wf, p.m_wf, p.m_wr, p.m_wr])
    A = np.zeros((14, 14))
    A[:7, 7:] = np.eye(7)
    A[7:, :7] = -Minv @ K
    A[7:, 7:] = -Minv @ C
    B_road = np.zeros((14, 4))
    B_force = np.zeros((14, 4))
    for i in range(4):
        B_road[7:, i] = Minv @ w[i]
        B_force[7:, i] = Minv @ g[i]
    return A, B_road, B_force, np.array(g)


def test_full_car_read_off_its_derivative_is_the_heave_pitch_roll_model_with_bars():
    p = FULL
    k = np.array([p.k_sf, p.k_sf, p.k_sr, p.k_sr])
    c = np.array([p.c_sf, p.c_sf, p.c_sr, p.c_sr])
    lin = linear_plant(FullCar(p))
    A, B_road, B_force, g = _full_by_hand(p, k, c)
    assert lin.heave == 7
    _close(lin.A, A)
    _close(lin.B_road, B_road)
    _close(lin.B_force, B_force)
    _close(lin.B_v_r, B_road * [p.c_tf, p.c_tf, p.c_tr, p.c_tr])
    A0 = _full_by_hand(p, 0 * k, 0 * c)[0]
    _close(lin.A0, A0)
    for i, unit in enumerate(np.eye(4)):
        _close(lin.AK[i], (_full_by_hand(p, k[i] * unit, 0 * c)[0] - A0) / k[i])
        _close(lin.AC[i], (_full_by_hand(p, 0 * k, c[i] * unit)[0] - A0) / c[i])
    _close(lin.deflection, np.hstack([g, np.zeros((4, 7))]))
    Am, B, Cm, D = FullCar(p).linear_model()
    _close(Am, A)
    _close(B[:, 4:], B_force)
    _close(Cm[4], A[7])


# --- the reader ---------------------------------------------------------------------------


def test_the_linear_model_leaves_the_nonlinear_terms_out():
    nl = Nonlinearities(tyre_lift_off=True, bump_stop_gap=0.04, spring_k3=2e6,
                        damper_rebound_ratio=2.5)
    for model, with_nl in ((QUARTER, dataclasses.replace(QUARTER, nonlinear=nl)),
                           (HalfCar(HALF), HalfCar(dataclasses.replace(HALF, nonlinear=nl)))):
        a, b = linear_plant(model), linear_plant(with_nl)
        for name in ("A", "A0", "AK", "AC", "B_road", "B_force", "deflection"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def _quarter_f(cubic=0.0, offset=0.0):
    def f(s, K, C, f_r, u):
        F = -K[0] * (s[0] - s[1]) - cubic * K[0] * (s[0] - s[1]) ** 3 - C[0] * (s[2] - s[3])
        return np.array([s[2], s[3], (F + u[0]) / 400.0 + offset,
                         (-F - u[0] + f_r[0] - 1.5e5 * s[1]) / 40.0])
    return f


def test_the_reader_refuses_a_derivative_that_is_not_affine():
    args = (4, 1, [1.0e4], [1.0e3], [1.5e5], [0.0], 2, ("x_b", "x_w", "v_b", "v_w"))
    lin = read_linear(_quarter_f(), *args, "test car")
    _close(lin.B_force[:, 0], [0.0, 0.0, 1 / 400.0, -1 / 40.0])
    for bad in (_quarter_f(cubic=1.0), _quarter_f(offset=0.1)):
        with pytest.raises(InputError, match="not affine"):
            read_linear(bad, *args, "test car")
    with pytest.raises(InputError, match="model"):
        linear_plant(object())
