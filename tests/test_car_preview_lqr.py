"""The car preview LQR (`controllers.car_preview_lqr`).

References: (a) a half car with I_y = m_s·a·b (`half_car.SEED`: two of the seed's quarter
cars) is two independent quarter cars, so its preview LQR must be the quarter car's
`PreviewLQR` on each axle, desired forces to 1e-9 relative on random observations; (b) with
N = 0 it is the discretised `CarLQR`, whose gain tends to the continuous one as dt → 0;
(c) on a linear plant the law's gain solves the augmented problem's Riccati equation.
"""

from __future__ import annotations

import numpy as np
import pytest

from suspensionlab.controllers.car_lqr import CarLQR
from suspensionlab.controllers.car_preview_lqr import CarPreviewLQR
from suspensionlab.controllers.lqr import gain
from suspensionlab.controllers.mpc import MPC, CarMPC
from suspensionlab.controllers.per_corner import corner_params
from suspensionlab.controllers.preview_lqr import PreviewLQR
from suspensionlab.roads.two_track import iso8608_two_track
from suspensionlab.rollout import observations
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle.corner_car import FullCar, HalfCar
from suspensionlab.vehicle.half_car import SEED


def _quarter_obs(car, obs: np.ndarray, c: int, obs_set: str) -> np.ndarray:
    """Corner c's quarter-car observation (``state`` or ``state-preview:N``) read off the
    car's observation of the same set."""
    g = car.geometry
    D, C = g.n_dof, g.n_corners
    b = observations.layout(obs_set, car.n_states, C)
    q = observations.layout(obs_set)
    s = obs[:, b["state"]]
    out = np.zeros((obs.shape[0], observations.dimension(obs_set, 4, 1)))
    out[:, observations.STATE_X_B] = s[:, :D] @ g.T[c]
    out[:, observations.STATE_V_B] = s[:, D + C:2 * D + C] @ g.T[c]
    out[:, observations.STATE_X_W] = s[:, D + c]
    out[:, observations.STATE_V_W] = s[:, 2 * D + C + c]
    out[:, q["x_r"]] = obs[:, b["x_r"]][:, c:c + 1]
    out[:, q["v_r"]] = obs[:, b["v_r"]][:, c:c + 1]
    if "preview" in b:
        n = q["preview"].stop - q["preview"].start
        out[:, q["preview"]] = obs[:, b["preview"]].reshape(obs.shape[0], C, n)[:, c]
    return out


@pytest.mark.parametrize("n", [0, 1, 12])
def test_a_decoupled_half_car_is_two_quarter_car_preview_lqrs(n):
    car = HalfCar(SEED)
    law = CarPreviewLQR(car, n_preview=n)
    d = observations.dimension(law.observation, car.n_states, car.n_corners)
    obs = np.random.default_rng(n).normal(0.0, 0.02, (16, d))
    got = law.desired_force(obs)
    for c in range(2):
        quarter = PreviewLQR(corner_params(car, c), n_preview=n)
        want = quarter.desired_force(_quarter_obs(car, obs, c, law.observation))
        np.testing.assert_allclose(got[:, c], want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


@pytest.mark.parametrize("vehicle", [HalfCar(), FullCar()], ids=["half", "full"])
def test_without_preview_it_is_the_discretised_car_lqr(vehicle):
    """N = 0 tends to the continuous CarLQR's gain as dt → 0, first order in dt: relative
    error max|K_d − K_c| / max|K_c| 0.150 / 0.104 (half / full) at dt = 1e-3 s and
    0.0141 / 0.0098 at 1e-4 s (1.29 / 0.97 at the paper's 0.01 s, as the quarter car's)."""
    cont = CarLQR(vehicle).K
    err = {dt: np.abs(CarPreviewLQR(vehicle, n_preview=0, dt=dt).K - cont).max()
           / np.abs(cont).max() for dt in (1e-3, 1e-4)}
    assert err[1e-3] < 0.2 and err[1e-4] < 0.02 and err[1e-4] < 0.12 * err[1e-3]


@pytest.mark.parametrize("vehicle", [HalfCar(), FullCar()], ids=["half", "full"])
def test_the_gain_solves_the_augmented_riccati_equation(vehicle):
    law = CarPreviewLQR(vehicle, n_preview=10)
    A, B, Q, R, N, P = law.A, law.B, law.Q, law.R, law.N, law.P
    K = gain(A, B, R, N, P)
    residual = A.T @ P @ A - (A.T @ P @ B + N) @ K + Q - P
    assert np.abs(residual).max() <= 1e-9 * np.abs(P).max()
    np.testing.assert_allclose(law.K, K, rtol=1e-12, atol=1e-12 * np.abs(K).max())
    assert np.abs(np.linalg.eigvals(A - B @ K)).max() < 1.0


def test_car_mpc_on_a_decoupled_half_car_is_two_quarter_car_mpcs():
    """The half car's QP separates into the axles' (dynamic index 1): the first moves are
    the quarter car's MPC on each axle, with the actuator box and the stroke active."""
    car = HalfCar(SEED)
    n, H = 8, 12
    mpc = CarMPC(car, horizon=H, n_preview=n, stroke=0.02, eps=1e-10)
    d = observations.dimension(mpc.observation, car.n_states, car.n_corners)
    obs = np.random.default_rng(4).normal(0.0, 0.02, (6, d))
    got = mpc.desired_force(obs)
    assert set(mpc.statuses) == {"solved"}
    for c in range(2):
        quarter = MPC(corner_params(car, c), horizon=H, n_preview=n, stroke=0.02, eps=1e-10)
        want = quarter.desired_force(_quarter_obs(car, obs, c, mpc.observation))
        np.testing.assert_allclose(got[:, c], want, rtol=1e-5, atol=1e-5 * np.abs(want).max())


@pytest.mark.parametrize("force", [None, 2000.0], ids=["seed", "force"])
def test_car_mpc_unconstrained_with_terminal_cost_is_the_car_preview_lqr(force):
    car = FullCar(force_max=force)
    mpc = CarMPC(car, horizon=6, n_preview=5, bounded=False, stroke=10.0, eps=1e-10)
    lqr = CarPreviewLQR(car, n_preview=5)
    d = observations.dimension(mpc.observation, car.n_states, car.n_corners)
    obs = np.random.default_rng(5).normal(0.0, 0.01, (4, d))
    want = lqr.desired_force(obs)
    np.testing.assert_allclose(mpc.desired_force(obs), want, rtol=0,
                               atol=1e-6 * np.abs(want).max())


def test_car_mpc_in_the_closed_loop_stays_in_bounds_and_solves_every_step():
    car = FullCar()
    mpc = CarMPC(car, horizon=8, n_preview=8)
    road = iso8608_two_track("D", 60.0, np.random.default_rng(3), track=1.4, dx=0.01)
    rec = simulate(car, [road, road], mpc, steps=60, speed=20.0, substeps=2)
    assert len(mpc.statuses) == 2 * 60 and set(mpc.statuses) == {"solved"}
    p = [corner_params(car, c) for c in range(4)]
    for c in range(4):
        assert np.all(rec.k_a[:, :, c] >= p[c].k_a_min - 1e-9)
        assert np.all(rec.k_a[:, :, c] <= p[c].k_a_max + 1e-9)
        assert np.all(np.abs(rec.c_a[:, :, c]) <= p[c].c_a_max + 1e-9)
