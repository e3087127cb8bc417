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


def _least_norm_on_segment(a_k, a_c, t, lo, hi, grid=None):
    """Reference for `realise_force` at one point, written without it: the least-norm
    (κ, γ) on the line a_k·κ + a_c·γ = −t inside the box [lo, hi] (normalised units).

    The larger coefficient is eliminated, so the segment is one free coordinate u on an
    interval and the objective a convex quadratic in u: its stationary point clipped to the
    interval (`grid=None`), or the best of `grid` equally spaced points on the interval (a
    brute force that knows no calculus; convexity puts its pick within one spacing of the
    minimiser). Either way a fixed number of operations: nothing to converge.
    """
    swap = abs(a_c) > abs(a_k)                   # eliminate the coordinate with the larger |a|
    a_x, a_u = (a_c, a_k) if swap else (a_k, a_c)
    (x_lo, u_lo), (x_hi, u_hi) = (lo[::-1], hi[::-1]) if swap else (lo, hi)
    # x(u) = (−t − a_u·u)/a_x in [x_lo, x_hi]  <=>  u between these two values:
    if a_u != 0:
        u1, u2 = (-t - a_x * x_lo) / a_u, (-t - a_x * x_hi) / a_u
        u_lo, u_hi = max(u_lo, min(u1, u2)), min(u_hi, max(u1, u2))
    if u_lo > u_hi:                              # a single corner, split by rounding
        assert u_lo - u_hi < 1e-12
        u_lo = u_hi = 0.5 * (u_lo + u_hi)
    if grid is None:                             # d/du [x(u)² + u²] = 0
        u = float(np.clip(-a_u * t / (a_x**2 + a_u**2), u_lo, u_hi))
    else:
        us = np.linspace(u_lo, u_hi, grid)
        u = us[np.argmin(((t + a_u * us) / a_x) ** 2 + us**2)]
    x = (-t - a_u * u) / a_x
    return (u, x) if swap else (x, u)


def test_realise_force_against_brute_force():
    rng = np.random.default_rng(5)
    n = 200
    d = rng.normal(0, 0.02, n) * (rng.random(n) > 0.1)
    d_dot = rng.normal(0, 0.2, n) * (rng.random(n) > 0.1)
    f = rng.normal(0, 150, n)
    k, c = realise_force(f, d, d_dot, PAPER)
    assert np.all((k >= PAPER.k_a_min) & (k <= PAPER.k_a_max))
    assert np.all((c >= PAPER.c_a_min) & (c <= PAPER.c_a_max))
    # The achievable range from the four corners of the box (a linear force's extremes).
    corners = [force(kk, cc, d, d_dot) for kk in (PAPER.k_a_min, PAPER.k_a_max)
               for cc in (PAPER.c_a_min, PAPER.c_a_max)]
    target = np.clip(f, np.min(corners, axis=0), np.max(corners, axis=0))
    f_min, f_max = achievable_force_range(d, d_dot, PAPER)
    np.testing.assert_allclose([f_min, f_max], [np.min(corners, 0), np.max(corners, 0)],
                               rtol=0, atol=1e-12)
    assert np.all(np.abs(force(k, c, d, d_dot) - target) <= 1e-9 * (1 + np.abs(f)))
    # Two independent references, closed form and brute force, for the least normalised norm
    # (κ, γ) = (k_a/7500, c_a/1200) subject to the force and the box.
    s_k, s_c = 7500.0, 1200.0
    lo = (PAPER.k_a_min / s_k, PAPER.c_a_min / s_c)
    hi = (PAPER.k_a_max / s_k, PAPER.c_a_max / s_c)
    assert (0 < (d == 0).sum() < n and 0 < (d_dot == 0).sum() < n
            and (target != f).sum() > 10)        # the axis-parallel lines and the corners occur
    for i in range(n):
        if d[i] == 0 and d_dot[i] == 0:
            assert k[i] == 0 and c[i] == 0
            continue
        a_k, a_c = d[i] * s_k, d_dot[i] * s_c
        closed = _least_norm_on_segment(a_k, a_c, target[i], lo, hi)
        # The reference is itself a feasible point: on the line (to rounding), in the box.
        assert a_k * closed[0] + a_c * closed[1] == pytest.approx(-target[i], abs=1e-9)
        assert lo[0] - 1e-12 <= closed[0] <= hi[0] + 1e-12
        assert lo[1] - 1e-12 <= closed[1] <= hi[1] + 1e-12
        assert k[i] / s_k == pytest.approx(closed[0], abs=1e-9)
        assert c[i] / s_c == pytest.approx(closed[1], abs=1e-9)
        # 200 001 points on an interval of length ≤ 1: spacing ≤ 5e-6, and the eliminated
        # coordinate moves by at most as much (|a_u| ≤ |a_x|), within the 1e-5 below.
        grid = _least_norm_on_segment(a_k, a_c, target[i], lo, hi, grid=200_001)
        assert k[i] / s_k == pytest.approx(grid[0], abs=1e-5)
        assert c[i] / s_c == pytest.approx(grid[1], abs=1e-5)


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
