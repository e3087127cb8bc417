"""Force realisation with the bounded spring and damper, on hand-made cases and a brute force."""

import numpy as np
import pytest

from suspensionlab.controllers import achievable_force_range, damping_for_force, realise_force
from suspensionlab.vehicle.params import PAPER


def force(k_a, c_a, d, d_dot):
    return -k_a * d - c_a * d_dot


@pytest.mark.parametrize("f,d,d_dot,k_exp,c_exp", [
    (-30.0, 0.01, 0.0, 3000.0, 0.0),       # stiffness alone: −k·0.01 = −30
    (-100.0, 0.01, 0.0, 5000.0, 0.0),      # beyond k_a_max: projected to −50 N
    (100.0, 0.01, 0.0, -2500.0, 0.0),      # beyond k_a_min: projected to +25 N
    (-30.0, 0.0, 0.1, 0.0, 300.0),         # damping alone
    (90.0, 0.0, 0.1, 0.0, -600.0),         # beyond c_a_min: +60 N
    (0.0, 0.02, -0.3, 0.0, 0.0),           # zero force: the passive setting
    (50.0, 0.0, 0.0, 0.0, 0.0),            # no deflection, no rate: nothing achievable
])
def test_realise_force_hand_made(f, d, d_dot, k_exp, c_exp):
    k, c = realise_force(np.array([f]), np.array([d]), np.array([d_dot]), PAPER)
    assert k[0] == pytest.approx(k_exp, abs=1e-9)
    assert c[0] == pytest.approx(c_exp, abs=1e-9)


def test_realise_force_least_norm_point_of_a_line():
    # d = 0.01, ḋ = 0.1, f = 50 N inside the range: the least-norm point of
    # (d·7500)κ + (ḋ·1200)γ = −50 is −50·(75, 120)/(75² + 120²) in (κ, γ).
    k, c = realise_force(np.array([50.0]), np.array([0.01]), np.array([0.1]))
    n2 = 75.0**2 + 120.0**2
    assert k[0] == pytest.approx(-50 * 75 / n2 * 7500, rel=1e-12)
    assert c[0] == pytest.approx(-50 * 120 / n2 * 1200, rel=1e-12)
    assert force(k, c, 0.01, 0.1)[0] == pytest.approx(50.0, rel=1e-12)


def test_realise_force_against_brute_force():
    rng = np.random.default_rng(5)
    n = 200
    d = rng.normal(0, 0.02, n) * (rng.random(n) > 0.1)
    d_dot = rng.normal(0, 0.2, n) * (rng.random(n) > 0.1)
    f = rng.normal(0, 150, n)
    k, c = realise_force(f, d, d_dot, PAPER)
    assert np.all((k >= PAPER.k_a_min) & (k <= PAPER.k_a_max))
    assert np.all((c >= PAPER.c_a_min) & (c <= PAPER.c_a_max))
    f_min, f_max = achievable_force_range(d, d_dot, PAPER)
    assert np.all(np.abs(force(k, c, d, d_dot) - np.clip(f, f_min, f_max))
                  <= 1e-9 * (1 + np.abs(f)))
    # An independent solver: least normalised norm subject to the force and the box (SLSQP).
    from scipy.optimize import minimize

    s_k, s_c = 7500.0, 1200.0
    for i in range(0, n, 10):
        target = np.clip(f[i], f_min[i], f_max[i])
        res = minimize(lambda p: p[0] ** 2 + p[1] ** 2, x0=[0.1, 0.1], method="SLSQP",
                       bounds=[(-2500 / s_k, 5000 / s_k), (-0.5, 0.5)],
                       constraints=[{"type": "eq", "fun": lambda p, i=i, t=target: (
                           -p[0] * s_k * d[i] - p[1] * s_c * d_dot[i] - t) / 100.0}],
                       options={"ftol": 1e-14, "maxiter": 200})
        if d[i] == 0 and d_dot[i] == 0:
            assert k[i] == 0 and c[i] == 0
            continue
        assert res.success
        assert k[i] / s_k == pytest.approx(res.x[0], abs=1e-5)
        assert c[i] / s_c == pytest.approx(res.x[1], abs=1e-5)


def test_achievable_force_range_corners():
    f_min, f_max = achievable_force_range(np.array([0.01, -0.01]), np.array([0.1, 0.1]))
    # d = 0.01, ḋ = 0.1: −k·d over [−2500, 5000] is [−50, 25]; −c·ḋ over [−600, 600] is [−60, 60].
    np.testing.assert_allclose(f_min, [-110.0, -85.0])
    np.testing.assert_allclose(f_max, [85.0, 110.0])


def test_damping_for_force():
    # Whole damper c_b + c_a realises f = −c·ḋ; c_b = 1500.
    c = damping_for_force(np.array([-200.0, -100.0, -50.0, -1000.0, 50.0, 10.0]),
                          np.array([0.1, 0.1, 0.1, 0.1, 0.1, 0.0]))
    np.testing.assert_allclose(c, [500.0, -500.0, -600.0, 600.0, -600.0, -600.0])
