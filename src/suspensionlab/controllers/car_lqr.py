"""Clipped-optimal LQR for the half and full car, on the car's own linear model.

The quarter car's `ClippedLQR`, generalised corner by corner. With the car's linear
model ṡ = A s + B_r x_r + B_f f (`vehicle.linear.linear_plant`, read off the car's
derivative: f the ideal force at each corner), the state is taken relative to the static
equilibrium on the current road heights, s_eq(x_r) = −A⁻¹ B_r x_r (for the quarter car:
body and wheel on the road, the relative coordinates of `ClippedLQR`), so a road that
rises under the car asks for no force. The LQR minimises

    J = ∫ Σ_c [ a_c² + q_v·v_c² + q_d·d_c² + q_t·t_c² + r·f_c² ] dt

with, at corner c, a_c and v_c the body's acceleration and velocity, d_c the suspension
deflection and t_c the wheel's deviation from its equilibrium: for one corner, exactly the
quarter car's cost, and the quarter car's tuned weights (`tuned`) are the defaults. A car
with more corners than body DOF (the full car) cannot set every corner's acceleration
independently (a warp of the four forces moves no body DOF), so there r gets a floor of
1e-3 of the force-to-acceleration scale (mean (1/m)² over corners, ~1e-8 1/kg² for
CommonRoad vehicle 1): with no floor the warp forces grow without bound and their
clipping makes the law worse than passive; with it, the law beats passive (tests/
test_controllers_car_lqr.py: mean |ż| below 0.9 of passive on a two-track ISO D road).
Each corner's force f_c = −(K (s − s_eq))_c is realised by its bounded
(k_a, c_a) (`actuator.realise_force`), as in `ClippedLQR`; on the force actuator
(``force_max``) it is applied as it is, clipped to ±F_max. It reads the ``state`` set.
"""

from __future__ import annotations

import numpy as np

from ..rollout.observations import layout
from ..vehicle.linear import linear_plant
from .lqr import lqr_gain, lqr_weights
from .per_corner import corner_params, realise_corners


def equilibrium(plant) -> np.ndarray:
    """E of the static equilibrium on the road heights, s_eq = E·x_r = −A⁻¹·B_x_r·x_r, (S, C)."""
    return -np.linalg.solve(plant.A, plant.B_x_r)


def car_cost(vehicle, q_v: float, q_d: float, q_t: float, r: float):
    """(plant, Q, N, R) of the cost ∫ xᵀQx + 2xᵀNf + fᵀRf over (s − s_eq, f) (module
    docstring), on the car's linear model (`linear_plant`), R with its warp floor."""
    g = vehicle.geometry
    C, D, T = g.n_corners, g.n_dof, g.T
    plant = linear_plant(vehicle)
    A, B_f = plant.A, plant.B_force
    S = A.shape[0]
    v0 = D + C
    # Corner outputs as rows over (s, f): a_c, v_c, d_c, t_c.
    Ca, Da = T @ A[v0:v0 + D], T @ B_f[v0:v0 + D]
    Cv = np.zeros((C, S))
    Cv[:, v0:v0 + D] = T
    Cd = plant.deflection
    Ct = np.zeros((C, S))
    Ct[:, D:D + C] = np.eye(C)
    Q = Ca.T @ Ca + q_v * Cv.T @ Cv + q_d * Cd.T @ Cd + q_t * Ct.T @ Ct
    N = Ca.T @ Da
    floor = 1e-3 * np.trace(Da.T @ Da) / C if np.linalg.matrix_rank(Da) < C else 0.0
    R = Da.T @ Da + max(r, floor) * np.eye(C)
    return plant, Q, N, R


class CarLQR:
    """LQR force per corner on a half or full car's linear model, realised in bounds.

    Parameters
    ----------
    vehicle : VehicleModel
        A half or full car (`vehicle.corner_car`).
    q_v, q_d, q_t, r : float, optional
        The cost's weights (module docstring); the quarter car's tuned ones if None.
    """

    name = "lqr"
    observation = "state"

    def __init__(self, vehicle, q_v: float | None = None, q_d: float | None = None,
                 q_t: float | None = None, r: float | None = None) -> None:
        self.vehicle = vehicle
        g = vehicle.geometry
        self.D, self.C = g.n_dof, g.n_corners
        self.q_v, self.q_d, self.q_t, self.r = lqr_weights(q_v, q_d, q_t, r)
        plant, Q, N, R = car_cost(vehicle, self.q_v, self.q_d, self.q_t, self.r)
        self.eq = equilibrium(plant)
        self.K, _ = lqr_gain(plant.A, plant.B_force, Q, R, N)
        self.corners = [corner_params(vehicle, c) for c in range(self.C)]
        blocks = layout("state", vehicle.n_states, self.C)
        self._state, self._x_r = blocks["state"], blocks["x_r"]

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        """Stateless."""

    def desired_force(self, obs: np.ndarray) -> np.ndarray:
        """f = −K (s − s_eq(x_r)) per corner (n, C) [N]."""
        obs = np.asarray(obs, dtype=np.float64)
        s_rel = obs[:, self._state] - obs[:, self._x_r] @ self.eq.T
        return -(s_rel @ self.K.T)

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        return realise_corners(self.desired_force(obs), obs[:, self._state], self.vehicle,
                               self.corners)

    def gains(self) -> dict[str, float]:
        return {"q_v": self.q_v, "q_d": self.q_d, "q_t": self.q_t, "r": self.r}
