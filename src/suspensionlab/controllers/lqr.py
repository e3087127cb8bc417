"""Clipped-optimal LQR: an LQR force on the quarter car's linear model, realised with (k_a, c_a).

The quarter car's linear model (`vehicle.linear.linear_plant`, read off its derivative:
x = [x_b, x_w, ẋ_b, ẋ_w], inputs x_r, ẋ_r and the ideal force f_a) is rewritten in
relative coordinates (`relative_model`)

    z = [d, ẋ_b, x_w − x_r, ẋ_w],  d = x_b − x_w,
    ż = A_z z + B_z f_a + E ẋ_r,

(a rigid shift of body, wheel and road together produces no force, so x_r
enters only through its rate ẋ_r, treated as the disturbance). The LQR
minimises

    J = ∫ ẍ_b² + q_v·ẋ_b² + q_d·d² + q_t·(x_w − x_r)² + r·f_a² dt,

with ẍ_b = C_a z + D_a f_a (a cross term between state and force), through
`scipy.linalg.solve_continuous_are`. The desired force f_a = −K z is then
realised by the (k_a, c_a) in bounds whose force is closest to it
(`actuator.realise_force`): the clipped-optimal law. It reads the full state and road
height (observation set "state").

With the fully active force actuator (``force_max``, `vehicle.model.QuarterCar`) the
force is applied as it is, clipped to ±F_max, and the gain is the **discrete** design
for the control step dt (`discretise`: the same cost integrated exactly
under the zero-order hold, solved with the DARE; `PreviewLQR` with no preview): the
continuous gain held over a 10 ms step drives the force actuator between its bounds
(hump mean |ẍ_b| +169 % against passive with F_max = 2000 N; BENCHMARKS.md, "preview
on the fully active actuator"), the discrete one does not (tests/test_actuation_force.py).
On the seed's (k_a, c_a) actuator the realisable force is bounded by the passive
element's reach, so the continuous gain stays the law there (the tuned weights are its).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..common.validation import InputError, require_nonnegative, require_positive
from ..roads.paper import PAPER_DT
from ..rollout.observations import STATE_V_B, STATE_V_W, STATE_X_B, STATE_X_R, STATE_X_W
from ..vehicle.linear import linear_plant
from ..vehicle.params import PAPER, QuarterCarParams
from .actuator import FeedbackLaw, realise_force
from .tuned import tuned

# The relative coordinates in the step's state order x = [x_b, x_w, ẋ_b, ẋ_w]:
# z = Z (x − e·x_r) and x = M z + e·x_r, with x_b = d + (x_w − x_r) + x_r, x_w = (x_w − x_r) + x_r.
_Z = np.array([[1.0, -1.0, 0.0, 0.0],
               [0.0, 0.0, 1.0, 0.0],
               [0.0, 1.0, 0.0, 0.0],
               [0.0, 0.0, 0.0, 1.0]])
_M = np.array([[1.0, 0.0, 1.0, 0.0],
               [0.0, 0.0, 1.0, 0.0],
               [0.0, 1.0, 0.0, 0.0],
               [0.0, 0.0, 0.0, 1.0]])
_E = np.array([1.0, 1.0, 0.0, 0.0])


class RelativeModel(NamedTuple):
    """The quarter car's linear model in z = [d, ẋ_b, x_w − x_r, ẋ_w]: ż = A z + B f_a +
    E ẋ_r, ẍ_b = c·z + d·f_a."""

    A: np.ndarray
    """(4, 4) [1/s, 1/s²]."""
    B: np.ndarray
    """(4, 1): per N of f_a."""
    E: np.ndarray
    """(4, 1): per m/s of ẋ_r, the kinematic −(x_w − x_r) rate plus `tyre`."""
    tyre: np.ndarray
    """(4, 1): the tyre damper's part of E, c_w·ẋ_r on the wheel [per m/s]."""
    c: np.ndarray
    """(1, 4): ẍ_b per unit z."""
    d: np.ndarray
    """(1, 1): ẍ_b per N of f_a [1/kg]."""


def relative_model(params: QuarterCarParams = PAPER) -> RelativeModel:
    """The quarter car's `vehicle.linear.linear_plant` in the relative coordinates z."""
    p = linear_plant(params)
    # A e + B_x_r = 0 (a rigid shift with the road produces no force), so x_r drops out
    # (tests/test_controllers_lqr.py checks it).
    tyre = _Z @ p.B_v_r
    return RelativeModel(A=_Z @ p.A @ _M, B=_Z @ p.B_force, E=tyre - (_Z @ _E)[:, None],
                         tyre=tyre, c=(p.A[p.heave] @ _M)[None, :],
                         d=p.B_force[p.heave:p.heave + 1])


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
             N: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time LQR: u = −K x minimising ∫ xᵀQx + 2xᵀNu + uᵀRu dt.

    Returns
    -------
    K : ndarray, shape (m, n)
        K = R⁻¹(BᵀP + Nᵀ).
    P : ndarray, shape (n, n)
        The stabilising solution of AᵀP + PA − (PB + N)R⁻¹(BᵀP + Nᵀ) + Q = 0.
    """
    from scipy.linalg import solve_continuous_are  # here: the registry imports this module

    A, B, Q, R = (np.atleast_2d(np.asarray(x, dtype=np.float64)) for x in (A, B, Q, R))
    N = np.zeros((A.shape[0], B.shape[1])) if N is None else np.atleast_2d(N)
    P = solve_continuous_are(A, B, Q, R, s=N)
    K = np.linalg.solve(R, B.T @ P + N.T)
    return K, P


def relative_state_space(params: QuarterCarParams = PAPER
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A_z, B_z, E) of `relative_model`: z = [d, ẋ_b, x_w − x_r, ẋ_w]; inputs f_a and ẋ_r."""
    m = relative_model(params)
    return m.A, m.B, m.E


def lqr_weights(q_v: float | None = None, q_d: float | None = None, q_t: float | None = None,
                r: float | None = None) -> tuple[float, float, float, float]:
    """(q_v, q_d, q_t, r) of the LQR cost: the given ones, else the tuned (`tuned`), each
    checked >= 0."""
    out = []
    for name, value in (("q_v", q_v), ("q_d", q_d), ("q_t", q_t), ("r", r)):
        v = float(tuned("lqr", name) if value is None else value)
        require_nonnegative(v, name)
        out.append(v)
    return tuple(out)


class ClippedLQR(FeedbackLaw):
    """LQR force on the linear model, realised within the actuator bounds.

    Parameters
    ----------
    params : QuarterCarParams
    q_v : float, [1/s²]
        Weight of ẋ_b² relative to ẍ_b².
    q_d : float, [1/s⁴]
        Weight of the deflection d².
    q_t : float, [1/s⁴]
        Weight of the tyre deflection (x_w − x_r)².
    r : float, [1/kg²]
        Extra weight of f_a² (ẍ_b² already weighs f_a by 1/m_b²).
    force_max : float, optional, [N]
        Drive the force actuator u ∈ [−F_max, F_max] (one action, u/F_max) with the
        discrete LQR force (for the step `dt`) clipped to it; None = realise the
        continuous LQR force with (k_a, c_a).
    dt : float, [s]
        Control step of the discrete design (used with `force_max` only).
    """

    name = "lqr"
    observation = "state"

    def __init__(self, params: QuarterCarParams = PAPER, q_v: float | None = None,
                 q_d: float | None = None, q_t: float | None = None, r: float | None = None,
                 name: str | None = None, force_max: float | None = None,
                 dt: float = PAPER_DT) -> None:
        super().__init__(params, name)
        if force_max is not None:
            require_positive(force_max, "force_max")
            force_max = float(force_max)
        require_positive(dt, "dt")
        self.force_max = force_max
        self.dt = float(dt)
        self.q_v, self.q_d, self.q_t, self.r = lqr_weights(q_v, q_d, q_t, r)
        self.K = self.gain_matrix()

    def gains(self) -> dict[str, float]:
        return {"q_v": self.q_v, "q_d": self.q_d, "q_t": self.q_t, "r": self.r}

    def gain_matrix(self) -> np.ndarray:
        """K of f_a = −K z, z = [d, ẋ_b, x_w − x_r, ẋ_w]; shape (1, 4): the continuous
        design, or with `force_max` the discrete one for `dt` (module docstring)."""
        if self.force_max is not None:
            lq = discretise(self.params, self.dt, self.q_v, self.q_d, self.q_t, self.r)
            return dlqr(lq.Phi, lq.Gamma, lq.Q, lq.R, lq.N)[0]
        m = relative_model(self.params)
        c_a, d_a = m.c, m.d                    # ẍ_b = c_a z + d_a f_a
        W = np.diag([self.q_d, self.q_v, self.q_t, 0.0])
        Q = c_a.T @ c_a + W
        N = c_a.T @ d_a
        R = d_a.T @ d_a + self.r
        K, _ = lqr_gain(m.A, m.B, Q, R, N)
        return K

    def desired_force(self, obs: np.ndarray) -> np.ndarray:
        """f_a = −K z [N] from "state" observations."""
        z = np.stack([obs[:, STATE_X_B] - obs[:, STATE_X_W], obs[:, STATE_V_B],
                      obs[:, STATE_X_W] - obs[:, STATE_X_R], obs[:, STATE_V_W]], axis=-1)
        return -(z @ self.K.T)[:, 0]

    def actuator(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = obs[:, STATE_X_B] - obs[:, STATE_X_W]
        d_dot = obs[:, STATE_V_B] - obs[:, STATE_V_W]
        return realise_force(self.desired_force(obs), d, d_dot, self.params)


@dataclass(frozen=True)
class DiscreteLQ:
    """The quarter car's ZOH model and its exactly integrated cost, one control step."""

    Phi: np.ndarray
    """e^{A_z dt}, shape (4, 4)."""
    Gamma: np.ndarray
    """Response to the held force f_a, shape (4, 1) [per N]."""
    G: np.ndarray
    """Response to the road increment Δ_k, shape (4, 1) [per m]."""
    W: np.ndarray
    """Per-step weight of y = [z, f_a, Δ], shape (6, 6): Σ yᵀW y = the continuous J."""

    @property
    def Q(self) -> np.ndarray:
        return self.W[:4, :4]

    @property
    def N(self) -> np.ndarray:
        return self.W[:4, 4:5]

    @property
    def R(self) -> np.ndarray:
        return self.W[4:5, 4:5]


def discretise(params: QuarterCarParams, dt: float, q_v: float, q_d: float, q_t: float,
               r: float) -> DiscreteLQ:
    """ZOH discretisation of the relative model and Van Loan's exact per-step cost.

    Parameters
    ----------
    dt : float, [s]
        Control step.
    q_v, q_d, q_t, r : float
        ClippedLQR's continuous weights (same units and meaning).
    """
    if not (dt > 0 and np.isfinite(dt)):
        raise InputError(f"dt = {dt}: must be > 0")
    m = relative_model(params)
    # Inputs held over the step: f_a, and Δ through the tyre damper's road velocity Δ/dt.
    F = np.zeros((6, 6))
    F[:4, :4] = m.A
    F[:4, 4:5] = m.B
    F[:4, 5:6] = m.tyre / dt
    c_a = np.concatenate([m.c[0], m.d[0], [0.0]])[None, :]        # ẍ_b = c_a·y
    W = c_a.T @ c_a + np.diag([q_d, q_v, q_t, 0.0, r, 0.0])
    E22, W_d = van_loan(F, W, dt)
    Phi = E22[:4, :4]
    Gamma = E22[:4, 4:5]
    # The road's step at the end of the interval moves x_w − x_r by −Δ.
    G = E22[:4, 5:6] + np.array([[0.0], [0.0], [-1.0], [0.0]])
    return DiscreteLQ(Phi, Gamma, G, W_d)


def van_loan(F: np.ndarray, W: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(e^{F·dt}, W_d = ∫₀^dt e^{Fᵀs} W e^{Fs} ds) of ẏ = F y: the exact per-step weight
    of the continuous cost ∫ yᵀ W y dt (Van Loan, IEEE TAC 1978: expm([[−Fᵀ, W], [0, F]]·dt)
    = [[·, E12], [0, E22]], W_d = E22ᵀ E12)."""
    from scipy.linalg import expm  # here: the registry imports this module

    n = F.shape[0]
    big = np.zeros((2 * n, 2 * n))
    big[:n, :n] = -F.T
    big[:n, n:] = W
    big[n:, n:] = F
    E = expm(big * dt)
    E22 = E[n:, n:]
    W_d = E22.T @ E[:n, n:]
    return E22, 0.5 * (W_d + W_d.T)


def dlqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
         N: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Discrete LQR: u = −K x minimising Σ xᵀQx + 2xᵀNu + uᵀRu; returns (K, P)."""
    from scipy.linalg import solve_discrete_are

    N = np.zeros((A.shape[0], B.shape[1])) if N is None else N
    P = solve_discrete_are(A, B, Q, R, s=N)
    return gain(A, B, R, N, P), P


def gain(A, B, R, N, P) -> np.ndarray:
    """The DLQR gain (R + BᵀPB)⁻¹(BᵀPA + Nᵀ) of a Riccati solution P."""
    return np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A + N.T)
