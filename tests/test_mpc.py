"""Preview MPC (OSQP): equivalence with the preview LQR, bounds, solver status, stroke."""

import numpy as np
import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.controllers import MPC, PreviewLQR, make_controller
from suspensionlab.controllers.actuator import achievable_force_range, realise_force
from suspensionlab.roads.paper import paper_hump_road
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle import QuarterCar
from suspensionlab.vehicle.params import PAPER


def _obs(n=4, N=10, seed=0):
    rng = np.random.default_rng(seed)
    obs = np.zeros((n, 6 + N))
    obs[:, :4] = rng.normal(0, [0.02, 0.1, 0.01, 0.3], (n, 4))
    obs[:, 6:] = np.cumsum(rng.normal(0, 0.002, (n, N)), axis=1)
    return obs


@pytest.mark.parametrize("horizon", [5, 60])
def test_unconstrained_with_terminal_cost_is_the_preview_lqr(horizon):
    # With the LQR's P as terminal cost and no active constraint the first move is the
    # preview LQR's for any H (dynamic programming); OSQP at eps 1e-9: 1e-13 measured.
    obs = _obs()
    f_lqr = PreviewLQR(n_preview=10).desired_force(obs)
    mpc = MPC(n_preview=10, horizon=horizon, bounded=False, stroke=10.0, eps=1e-9)
    mpc.reset(len(obs))
    f = mpc.desired_force(obs)
    assert np.abs(f - f_lqr).max() <= 1e-6 * np.abs(f_lqr).max()
    assert set(mpc.statuses) == {"solved"}


def test_long_horizon_without_terminal_cost_approaches_the_preview_lqr():
    # Slow: the closed loop has a mode of radius 0.9996 per step; 1.46 % at H = 200 measured.
    obs = _obs()
    f_lqr = PreviewLQR(n_preview=10).desired_force(obs)
    mpc = MPC(n_preview=10, horizon=200, terminal=False, bounded=False, stroke=10.0, eps=1e-9)
    mpc.reset(len(obs))
    assert np.abs(mpc.desired_force(obs) - f_lqr).max() <= 0.02 * np.abs(f_lqr).max()


def test_rollout_in_bounds_and_solved_every_step():
    mpc = MPC(horizon=20, n_preview=20)
    ok = []
    desired = mpc.desired_force

    def checked(obs):
        f = desired(obs)
        d, d_dot = obs[:, 0] - obs[:, 1], obs[:, 2] - obs[:, 3]
        lo, hi = achievable_force_range(d, d_dot, PAPER)
        ok.append(np.all((f >= lo - 1e-9) & (f <= hi + 1e-9)))     # realisable before clipping
        k_a, c_a = realise_force(f, d, d_dot, PAPER)
        ok.append(np.all((k_a >= PAPER.k_a_min) & (k_a <= PAPER.k_a_max)
                         & (c_a >= PAPER.c_a_min) & (c_a <= PAPER.c_a_max)))
        return f

    mpc.desired_force = checked
    roads = [paper_hump_road(), paper_hump_road(height=0.05)]
    rec = simulate(None, roads, mpc, steps=200, dense=False)
    assert len(mpc.statuses) == 2 * 200 and set(mpc.statuses) == {"solved"}
    assert len(ok) == 2 * 200 and all(ok)
    assert np.all(np.isfinite(rec.v_b))
    times = np.array(mpc.solve_times)
    assert times.shape == (400,) and np.all(times > 0)
    assert len(mpc.solve_cpu_times) == 400 and min(mpc.solve_cpu_times) >= 0


def test_tight_stroke_lowers_the_deflection():
    # Measured on the hump: max |d| 87.6 mm with s_max = 0.15 m, 69.8 mm with 0.06 m.
    hump = paper_hump_road()
    d = []
    for s_max in (0.15, 0.06):
        rec = simulate(None, hump, MPC(stroke=s_max, horizon=30, n_preview=30), steps=250,
                       dense=False)
        d.append(np.abs(rec.x_b - rec.x_w).max())
    assert d[1] < d[0] - 0.01


def test_registry_and_validation():
    mpc = make_controller("mpc")
    assert isinstance(mpc, MPC) and mpc.observation == "state-preview:50"
    assert mpc.horizon == 50
    with pytest.raises(InputError, match="horizon"):
        MPC(horizon=0)
    with pytest.raises(ValueError, match="stroke"):
        MPC(stroke=0.0)


def test_force_actuator_plain_box_on_every_move_and_the_rollout_in_bounds():
    # The fully active force actuator: |u| <= F_max, a box independent of the state. 300 N
    # is reached on the humps (measured max |u| = F_max), so the box is active.
    F = 300.0
    car = QuarterCar(force_max=F)
    mpc = MPC(horizon=20, n_preview=20, force_max=F)
    moves = []
    desired = mpc.desired_force

    def checked(obs):
        f = desired(obs)
        moves.append(np.array([x[:mpc.horizon] * 1000.0 for x in mpc.qp.last]))   # all moves
        return f

    mpc.desired_force = checked
    roads = [paper_hump_road(), paper_hump_road(height=0.05)]
    rec = simulate(car, roads, mpc, steps=200, dense=False)
    assert set(mpc.statuses) == {"solved"}
    assert np.abs(np.array(moves)).max() <= F + 0.05      # OSQP's tolerance: 1e-5 kN
    assert np.abs(rec.u).max() <= F and np.isclose(np.abs(rec.u).max(), F)
    assert mpc.act(np.zeros((3, 26))).shape == (3, 1)


def test_force_actuator_inactive_box_is_the_preview_lqr_and_the_registry_passes_it():
    obs = _obs()
    lqr = PreviewLQR(n_preview=10, force_max=1e9)
    f_lqr = lqr.desired_force(obs)
    mpc = MPC(n_preview=10, horizon=5, stroke=10.0, eps=1e-9, force_max=1e9)
    mpc.reset(len(obs))
    assert np.abs(mpc.desired_force(obs) - f_lqr).max() <= 1e-6 * np.abs(f_lqr).max()
    np.testing.assert_allclose(lqr.act(obs)[:, 0], f_lqr / 1e9, rtol=1e-12)
    small = PreviewLQR(n_preview=10, force_max=1.0)
    assert np.array_equal(small.act(obs)[:, 0], np.clip(f_lqr, -1.0, 1.0))
    car = QuarterCar(force_max=2000.0)
    for name in ("mpc", "preview-lqr"):
        c = make_controller(name, vehicle=car)
        assert c.force_max == 2000.0
    assert make_controller("mpc").force_max is None
    with pytest.raises(ValueError, match="force_max"):
        MPC(force_max=0.0)
