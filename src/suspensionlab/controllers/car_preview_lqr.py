"""Optimal preview LQR for the half and full car: the road ahead of every wheel in the gain.

The quarter car's `preview_lqr.PreviewLQR` on a car's own linear model, with the cost of
`car_lqr.CarLQR` (per corner: body acceleration, body velocity, deflection, wheel
deviation, force; the quarter car's tuned weights, the full car's warp floor on r).

**Plant.** In z = s − s_eq(x_r) (`car_lqr.equilibrium`: the static equilibrium on the road
heights under the wheels) with the corner forces f and the road held over each control
step dt, as the rollout's design model (and the tyre damper's road velocity Δ_c/dt over
the step), ż = A z + B_f f + B_v Δ/dt, and at the step's end the road under corner c steps
by Δ_c, which moves z by −E Δ. Hence, exactly for the linear model,

    z_{k+1} = Φ z_k + Γ f_k + G Δ_k,   G = (the tyre damper's response) − E,

Φ, Γ and the per-step weight W_d of the continuous cost from one matrix exponential
(`lqr.van_loan`).

**Preview.** ``state-preview:N`` gives, per corner c, p_{c,j} = x_r,c(t + j·dt) − x_r,c(t),
j = 1..N (corner-major, `rollout.observations`), hence each corner's road increments
w_c = [Δ_c,k … Δ_c,k+N−1]. Each corner's register shifts on its own (w_c,k+1 = S w_c,k +
e_N·Δ_c,k+N), so X = [z; w_1; …; w_C] evolves as

    X_{k+1} = [[Φ, G·Sel], [0, blockdiag(S, …, S)]] X_k + [Γ; 0] f_k,

Sel picking each register's first entry. The rear wheels' register holds the road the
front wheels crossed a wheelbase earlier: a rear wheel's preview is exact up to the
wheelbase's travel time whatever the look-ahead sensor's range, and with the ideal
preview (the observation's) the register is exact throughout. The gain of f = −K X comes
from `preview_lqr.preview_dare` (the plant's own DARE, then N + 2 sweeps for the
registers). With N = 0 it is the discretised `CarLQR`.

Each corner's force is realised as `CarLQR` realises it: by its bounded (k_a, c_a)
(`actuator.realise_force`), or clipped to ±F_max on the force actuator.
"""

from __future__ import annotations

import numpy as np

from ..common.validation import InputError, require_positive
from ..roads.paper import PAPER_DT
from ..rollout.observations import layout
from .car_lqr import CarLQR, car_cost, equilibrium
from .lqr import van_loan
from .preview_lqr import DEFAULT_PREVIEW, increments, preview_dare


class CarPreviewLQR(CarLQR):
    """Discrete optimal preview LQR on a half or full car, realised within each corner's bounds.

    Parameters
    ----------
    vehicle : VehicleModel
        A half or full car (`vehicle.corner_car`); its ``force_max`` picks the actuator.
    n_preview : int
        Road samples ahead of every wheel N (observation ``state-preview:N``; N = 0 reads
        "state" and is the discretised `CarLQR`).
    dt : float, [s]
        Control step the law is designed for (the rollout's dt).
    q_v, q_d, q_t, r : float, optional
        `CarLQR`'s weights (the quarter car's tuned ones if None).
    """

    name = "preview-lqr"

    def __init__(self, vehicle, n_preview: int = DEFAULT_PREVIEW, dt: float = PAPER_DT,
                 q_v: float | None = None, q_d: float | None = None,
                 q_t: float | None = None, r: float | None = None) -> None:
        if int(n_preview) != n_preview or n_preview < 0:
            raise InputError(f"n_preview = {n_preview!r}: must be an integer >= 0")
        require_positive(dt, "dt")
        super().__init__(vehicle, q_v, q_d, q_t, r)
        self.n_preview = n = int(n_preview)
        self.dt = float(dt)
        self.observation = f"state-preview:{n}" if n else "state"
        plant, Q, N, R = car_cost(vehicle, self.q_v, self.q_d, self.q_t, self.r)
        self.plant = plant
        S, C = plant.n_states, plant.n_corners
        F = np.zeros((S + 2 * C, S + 2 * C))
        F[:S, :S] = plant.A
        F[:S, S:S + C] = plant.B_force
        F[:S, S + C:] = plant.B_v_r / self.dt
        W = np.zeros_like(F)
        W[:S, :S], W[:S, S:S + C], W[S:S + C, :S], W[S:S + C, S:S + C] = Q, N, N.T, R
        E22, W_d = van_loan(F, W, self.dt)
        Phi, Gamma = E22[:S, :S], E22[:S, S:S + C]
        G = E22[:S, S + C:] - equilibrium(plant)
        sel = np.zeros((C, C * n))                     # Δ_c = the first entry of register c
        if n:
            sel[np.arange(C), np.arange(C) * n] = 1.0
        dim = S + C * n
        A = np.zeros((dim, dim))
        A[:S, :S] = Phi
        A[:S, S:] = G @ sel
        for c in range(C):
            o = S + c * n
            A[o:o + n - 1, o + 1:o + n] = np.eye(max(n - 1, 0))
        B = np.zeros((dim, C))
        B[:S] = Gamma
        Wzz, Wzf, Wzd = W_d[:S, :S], W_d[:S, S:S + C], W_d[:S, S + C:]
        Wff, Wfd, Wdd = W_d[S:S + C, S:S + C], W_d[S:S + C, S + C:], W_d[S + C:, S + C:]
        Qa = np.zeros((dim, dim))
        Qa[:S, :S] = Wzz
        Qa[:S, S:] = Wzd @ sel
        Qa[S:, :S] = Qa[:S, S:].T
        Qa[S:, S:] = sel.T @ Wdd @ sel
        Na = np.vstack([Wzf, sel.T @ Wfd.T])
        self.A, self.B, self.Q, self.R, self.N = A, B, Qa, Wff, Na
        self.K, self.P = preview_dare(A, B, Qa, Wff, Na, n_plant=S, n_preview=n)
        blocks = layout(self.observation, vehicle.n_states, C)
        self._state, self._x_r = blocks["state"], blocks["x_r"]
        self._preview = blocks["preview"] if n else slice(0, 0)

    @property
    def K_z(self) -> np.ndarray:
        """Feedback gain on z = s − s_eq(x_r), shape (C, S)."""
        return self.K[:, :self.vehicle.n_states]

    @property
    def K_w(self) -> np.ndarray:
        """Preview gains on each corner's road increments ahead [N/m], shape (C, C·N)."""
        return self.K[:, self.vehicle.n_states:]

    def gains(self) -> dict[str, float]:
        return {**super().gains(), "n_preview": self.n_preview}

    def augmented_state(self, obs: np.ndarray) -> np.ndarray:
        """X = [z, w_1, …, w_C] from the observations, (n, S + C·N)."""
        obs = np.asarray(obs, dtype=np.float64)
        z = obs[:, self._state] - obs[:, self._x_r] @ self.eq.T
        p = obs[:, self._preview].reshape(obs.shape[0], self.C, self.n_preview)
        return np.concatenate([z, increments(p).reshape(obs.shape[0], -1)], axis=1)

    def desired_force(self, obs: np.ndarray) -> np.ndarray:
        """f = −K X per corner (n, C) [N]."""
        return -(self.augmented_state(obs) @ self.K.T)
