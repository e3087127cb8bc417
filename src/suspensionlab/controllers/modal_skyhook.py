"""Modal skyhook for a car: sky-hook forces on heave, pitch and roll, shared out to the corners.

The body's modal velocities q̇ = (ż, θ̇[, φ̇]) get sky-hook damping,

    Q = −(c_z·ż, c_θ·θ̇[, c_φ·φ̇])      [N, N·m, N·m],

and the corner forces f that produce Q with the least effort (Tᵀ f = Q, f = T (TᵀT)⁻¹ Q
with T the corner geometry, `vehicle.car`) are each realised by that corner's bounded
(k_a, c_a) as the clipped LQR realises its force (`actuator.realise_force`: the
achievable force closest to f_c at the corner's deflection and rate, the least-effort
setting); on the fully active force actuator (``force_max``) f_c is commanded as it is,
clipped to ±F_max. Where a corner cannot reach its share, the body gets less than Q.

Gains: the seed's tuned skyhook (`tuned`, c_sky for its 450 kg quarter body) per unit of
mass, c_z = c_sky·m_s/450, c_θ = c_sky·I_y/450, c_φ = c_sky·I_x/450 [N·m·s/rad]: the same
sky damping rate (34 1/s) on every mode. Not tuned for the car.

It reads the ``state`` observation (the body, the wheels and their rates, then the road
under each corner), so it acts on the true modal velocities, as a car with an inertial
measurement unit on the body would.
"""

from __future__ import annotations

import numpy as np

from ..common.validation import require_nonnegative
from ..rollout.observations import layout
from .per_corner import corner_params, realise_corners
from .tuned import tuned

SEED_BODY_MASS = 450.0
"""The sprung mass the seed's skyhook gain was tuned for [kg]."""


class ModalSkyhook:
    """Sky-hook damping of heave, pitch (and roll), distributed to the corners of a car.

    Parameters
    ----------
    vehicle : VehicleModel
        A half or full car (`vehicle.corner_car`).
    gains : sequence of float, optional
        (c_z [N·s/m], c_θ [N·m·s/rad] and, on the full car, c_φ); the seed's skyhook per
        unit mass if None.
    """

    name = "modal-skyhook"
    observation = "state"

    def __init__(self, vehicle, gains=None) -> None:
        g = vehicle.geometry
        self.vehicle = vehicle
        self.T = g.T
        self.D, self.C = g.n_dof, g.n_corners
        if gains is None:
            rate = tuned("skyhook", "c_sky") / SEED_BODY_MASS
            gains = rate * g.m_body
        self.gains = np.asarray(gains, dtype=np.float64)
        for i, c in enumerate(self.gains):
            require_nonnegative(float(c), f"modal gain {i}")
        self.share = self.T @ np.linalg.inv(self.T.T @ self.T)    # Q → least-norm f, (C, D)
        self.corners = [corner_params(vehicle, c) for c in range(self.C)]
        self._state = layout("state", vehicle.n_states, self.C)["state"]

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        """Stateless."""

    def forces(self, obs: np.ndarray) -> np.ndarray:
        """Desired corner forces f (n, C) [N] before realisation: f = T(TᵀT)⁻¹Q."""
        s = np.asarray(obs, dtype=np.float64)[:, self._state]
        q_dot = s[:, self.D + self.C:2 * self.D + self.C]
        return (-q_dot * self.gains) @ self.share.T

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        return realise_corners(self.forces(obs), obs[:, self._state], self.vehicle,
                               self.corners)

    def __repr__(self) -> str:
        return f"ModalSkyhook(gains={self.gains.tolist()})"
