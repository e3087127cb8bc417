"""LQR gains against closed-form Riccati solutions; the relative-coordinate model."""

import numpy as np
import pytest

from suspensionlab.controllers import ClippedLQR, lqr_gain, relative_state_space
from suspensionlab.vehicle.linear import linear_plant
from suspensionlab.vehicle.params import PAPER, QuarterCarParams


def test_double_integrator_closed_form():
    # ẍ = u, J = ∫ x² + ẋ² + u²: P = [[√3, 1], [1, √3]], K = [1, √3].
    K, P = lqr_gain([[0, 1], [0, 0]], [[0], [1]], np.eye(2), [[1.0]])
    s3 = np.sqrt(3.0)
    np.testing.assert_allclose(P, [[s3, 1], [1, s3]], rtol=1e-10)
    np.testing.assert_allclose(K, [[1, s3]], rtol=1e-10)


@pytest.mark.parametrize("a,b,q,r", [(-1.0, 1.0, 1.0, 1.0), (2.0, 0.5, 3.0, 0.1)])
def test_scalar_closed_form(a, b, q, r):
    # 2aP − b²P²/r + q = 0, stabilising root P = r(a + sqrt(a² + b²q/r))/b², K = bP/r.
    K, P = lqr_gain([[a]], [[b]], [[q]], [[r]])
    p = r * (a + np.sqrt(a * a + b * b * q / r)) / b**2
    assert P[0, 0] == pytest.approx(p, rel=1e-10)
    assert K[0, 0] == pytest.approx(b * p / r, rel=1e-10)


def test_cross_term_matches_the_completed_square():
    # With N: u = v − R⁻¹Nᵀx turns the problem into (A − BR⁻¹Nᵀ, Q − NR⁻¹Nᵀ) without N.
    A = np.array([[0.0, 1.0], [-2.0, -0.3]])
    B = np.array([[0.0], [1.0]])
    Q, R, N = np.diag([4.0, 1.0]), np.array([[0.5]]), np.array([[0.3], [0.2]])
    K, P = lqr_gain(A, B, Q, R, N)
    Ri = np.linalg.inv(R)
    K0, P0 = lqr_gain(A - B @ Ri @ N.T, B, Q - N @ Ri @ N.T, R)
    np.testing.assert_allclose(P, P0, rtol=1e-10)
    np.testing.assert_allclose(K, K0 + Ri @ N.T, rtol=1e-10)


def test_relative_state_space_is_the_linear_model_in_new_coordinates():
    lin = linear_plant(PAPER)                       # x = [x_b, x_w, ẋ_b, ẋ_w]
    A, B_x_r = lin.A, lin.B_x_r[:, 0]
    A_z, B_z, E = relative_state_space(PAPER)
    e = np.array([1.0, 1, 0, 0])
    np.testing.assert_allclose(A @ e + B_x_r, 0.0, atol=1e-9)      # rigid shift: no force
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A_z)),
                               np.sort_complex(np.linalg.eigvals(A)), rtol=1e-9)
    # ḋ = ẋ_b − ẋ_w; d/dt(x_w − x_r) = ẋ_w − ẋ_r.
    np.testing.assert_allclose(A_z[0], [0, 1, 0, -1])
    np.testing.assert_allclose(A_z[2], [0, 0, 0, 1])
    np.testing.assert_allclose(E[:, 0], [0, 0, -1, 0])
    np.testing.assert_allclose(B_z[:, 0], [0, 1 / PAPER.m_b, 0, -1 / PAPER.m_w])
    # With tyre damping ẋ_r also pushes the wheel, c_w·ẋ_r.
    p = QuarterCarParams(c_w=250.0)
    np.testing.assert_allclose(relative_state_space(p)[2][:, 0], [0, 0, -1, p.c_w / p.m_w],
                               rtol=1e-15)


def test_clipped_lqr_gain_solves_its_riccati_equation_and_stabilises():
    law = ClippedLQR(q_v=100.0, q_d=1e3, q_t=1e4, r=1e-8)
    A_z, B_z, _ = relative_state_space(PAPER)
    closed = A_z - B_z @ law.K
    assert np.linalg.eigvals(closed).real.max() < 0
    with pytest.raises(ValueError, match="q_d"):
        ClippedLQR(q_d=-1.0)
