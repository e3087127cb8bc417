"""Preview LQR: the state-preview set, the discretisation, LQR equivalence, bounds, preview."""

import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm

from suspensionlab.common.validation import InputError
from suspensionlab.controllers import ClippedLQR, PreviewLQR, make_controller
from suspensionlab.controllers.preview_lqr import discretise, dlqr
from suspensionlab.roads.paper import paper_hump_road
from suspensionlab.rollout import observations
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle.params import PAPER


def _signals(n=3, N=4, rng=None):
    rng = np.random.default_rng(0) if rng is None else rng
    f = lambda *s: rng.normal(size=s)  # noqa: E731
    return observations.Signals(state=f(n, 4), v_b=f(n, 1), v_w=f(n, 1), deflection=f(n, 1),
                                a_b=f(n, 1), x_r=f(n, 1), v_r=f(n, 1), prev_v_b=f(n, 1),
                                prev_v_w=f(n, 1), prev_v_r=f(n, 1), preview=f(n, 1, N))


def test_state_preview_layout_and_build():
    lay = observations.layout("state-preview:4")
    assert lay == {"state": slice(0, 4), "x_r": slice(4, 5), "v_r": slice(5, 6),
                   "preview": slice(6, 10)}
    assert observations.dimension("state-preview:4") == 10
    assert observations.dimension("state-preview:3", n_states=14, n_corners=4) == 14 + 8 + 12
    assert observations.preview_length("state-preview:7") == 7
    s = _signals()
    obs = observations.build("state-preview:4", s)
    np.testing.assert_array_equal(obs[:, :6], observations.build("state", s))
    np.testing.assert_array_equal(obs[:, 6:], s.preview[:, 0, :])
    for bad in ("state-preview:0", "state-preview:x", "state-preview"):
        with pytest.raises(InputError):
            observations.parse(bad)


def test_van_loan_cost_is_the_continuous_integral():
    dt, w = 0.01, dict(q_v=734.7, q_d=1.0, q_t=10.0, r=1e-7)
    lq = discretise(PAPER, dt, **w)
    law = ClippedLQR(**w)
    from suspensionlab.controllers.lqr import relative_state_space
    A_z, B_z, _ = relative_state_space(PAPER)
    z0, f = np.array([0.01, -0.2, 0.003, 0.5]), 300.0
    F = np.block([[A_z, B_z], [np.zeros((1, 5))]])
    c_a = np.concatenate([law_row(law), [1 / PAPER.m_b]])
    W = np.outer(c_a, c_a) + np.diag([w["q_d"], w["q_v"], w["q_t"], 0.0, w["r"]])
    y0 = np.append(z0, f)
    J, _ = quad_vec(lambda t: (expm(F * t) @ y0) @ W @ (expm(F * t) @ y0), 0, dt,
                    epsabs=0, epsrel=1e-12)
    y = np.append(y0, 0.0)
    assert y @ lq.W @ y == pytest.approx(J, rel=1e-9)
    np.testing.assert_allclose(lq.Phi, expm(A_z * dt), rtol=1e-12, atol=1e-14)


def law_row(law):
    from suspensionlab.controllers.lqr import relative_model
    return relative_model(law.params).c[0]


def test_zero_preview_is_the_discretised_lqr():
    plain = PreviewLQR(n_preview=0)
    lq = plain.lq
    K, _ = dlqr(lq.Phi, lq.Gamma, lq.Q, lq.R, lq.N)
    np.testing.assert_allclose(plain.K, K, rtol=1e-12)
    assert plain.observation == "state"
    law = PreviewLQR(n_preview=20)
    np.testing.assert_allclose(law.K_z, plain.K, rtol=1e-9)       # the plant block is unchanged
    rng = np.random.default_rng(1)
    obs = np.zeros((8, 26))
    obs[:, :6] = rng.normal(0, 0.05, (8, 6))
    np.testing.assert_allclose(law.desired_force(obs), plain.desired_force(obs[:, :6]),
                               rtol=1e-9, atol=1e-9)             # zero preview: same force
    # The augmented gain solves the augmented DARE; where scipy's DARE converges, the same.
    A, B, Q, R, N, P = law.A, law.B, law.Q, law.R, law.N, law.P
    res = A.T @ P @ A - (A.T @ P @ B + N) @ law.K + Q - P
    assert np.abs(res).max() < 1e-10 * np.abs(P).max()
    K_scipy, _ = dlqr(A, B, Q, R, N)
    np.testing.assert_allclose(law.K, K_scipy, rtol=1e-7, atol=1e-7 * np.abs(K_scipy).max())
    assert np.abs(np.linalg.eigvals(A - B @ law.K)).max() < 1
    assert np.abs(law.K_w).max() > 1e3                             # the preview acts


def test_discretised_lqr_tends_to_the_continuous_one():
    # Relative gain error max|K_d − K_c| / max|K_c|: 1.87 at dt = 0.01 s (the tyre-deflection
    # gain, nearly unweighted with q_t = 0, moves most), 0.20 at 1 ms, 0.018 at 0.1 ms: O(dt).
    K_c = ClippedLQR().K
    err = {dt: np.abs(PreviewLQR(n_preview=0, dt=dt).K - K_c).max() / np.abs(K_c).max()
           for dt in (1e-3, 1e-4)}
    assert err[1e-3] < 0.25 and err[1e-4] < 0.025 and err[1e-4] < 0.15 * err[1e-3]
    # In closed loop at dt = 0.01 s on the hump: mean |ẋ_b| within 0.5 % (0.18 % measured).
    hump = paper_hump_road()
    v = [np.abs(simulate(None, hump, c, dense=False).v_b).mean()
         for c in (ClippedLQR(), PreviewLQR(n_preview=0))]
    assert v[1] == pytest.approx(v[0], rel=5e-3)


def test_actions_within_bounds_before_clipping():
    law = PreviewLQR(n_preview=10)
    rng = np.random.default_rng(2)
    obs = rng.normal(0, [0.05, 0.05, 0.5, 0.5, 0.05, 0.5] + [0.02] * 10, (500, 16))
    k_a, c_a = law.actuator(obs)
    p = PAPER
    assert np.all((k_a >= p.k_a_min - 1e-9) & (k_a <= p.k_a_max + 1e-9))
    assert np.all((c_a >= p.c_a_min - 1e-9) & (c_a <= p.c_a_max + 1e-9))
    a = law.act(obs)
    assert a.shape == (500, 2) and np.all(np.abs(a) <= 1)


def test_preview_lowers_body_velocity_on_the_hump():
    # Paper protocol (dt 0.01 s, 1000 steps, 1 m/s, substeps 1). Measured mean |ẋ_b|:
    # discretised LQR 0.023047, preview 50 samples 0.023039 m/s (−0.03 %; ClippedLQR 0.023006):
    # the (k_a, c_a) actuator gives no force at d = ḋ = 0 before the hump and clips the
    # desired force on 93 % of steps, so the preview buys little here.
    hump = paper_hump_road()
    v0, v50 = (np.abs(simulate(None, hump, PreviewLQR(n_preview=N), dense=False).v_b).mean()
               for N in (0, 50))
    assert v50 < v0


def test_registry_and_validation():
    law = make_controller("preview-lqr")
    assert isinstance(law, PreviewLQR) and law.observation == "state-preview:50"
    with pytest.raises(InputError, match="n_preview"):
        PreviewLQR(n_preview=-1)
    with pytest.raises(ValueError, match="q_v"):
        PreviewLQR(q_v=-1.0)
