"""Optimal preview LQR: discrete-time LQ with the previewed road as augmented states.

Formulation (Tomizuka, "Optimum linear preview control with application to vehicle
suspension", ASME J. Basic Eng. 97(3), 1975, in its discrete-time form: the road
ahead is a shift register of N samples whose first entry drives the plant; the
sample entering the register's far end is unknown, zero-mean, and drops out of the
certainty-equivalent gain).

**Plant.** The quarter car's linear model (`vehicle.linear.linear_plant`) in the clipped
LQR's relative coordinates z = [d, ẋ_b, x_w − x_r, ẋ_w] (`lqr.relative_model`), with
the force f_a and the road held over each control step dt, as the rollout feeds them
(a zero-order hold: x_r(t_k) over [t_k, t_k+1), and the tyre damper's road velocity
(x_r(t_k+1) − x_r(t_k))/dt, zero with Table I's c_w = 0). Over one step z moves
with ż = A_z z + B_z f_a; at the step's end the road steps by Δ_k = x_r(t_k+1) − x_r(t_k),
which moves x_w − x_r by −Δ_k. Hence, exactly for the linear model,

    z_{k+1} = Φ z_k + Γ f_k + G Δ_k,

Φ = e^{A_z dt}, Γ and G from the same matrix exponential. The road enters only
through its increments, so an offset of the whole road changes nothing.

**Preview.** The set ``state-preview:N`` gives p_j = x_r(t + j·dt) − x_r(t), j = 1..N,
hence the increments w = [Δ_k, …, Δ_{k+N−1}] (Δ_{k+i} = p_{i+1} − p_i, p_0 = 0). The
register evolves as w_{k+1} = S w_k + e_N·Δ_{k+N} (S the shift), so the augmented
system X = [z; w] is

    X_{k+1} = [[Φ, G·e_1ᵀ], [0, S]] X_k + [Γ; 0] f_k,

and the gain of f = −K_z z − K_w w comes from its discrete algebraic Riccati equation:
the (z, z) block is the plant's own DARE (`scipy.linalg.solve_discrete_are`; the
register does not act on it), the preview blocks follow exactly from N + 2 sweeps of
the Riccati map (`preview_dare` says why not scipy's DARE on the whole pencil). So K_z
is the discrete LQR gain: with no preview (N = 0,
or a zero preview) the law is the discretised LQR (tests/test_preview_lqr.py).

**Cost.** The clipped LQR's continuous cost, J = ∫ ẍ_b² + q_v·ẋ_b² + q_d·d² +
q_t·(x_w − x_r)² + r·f_a² dt, integrated exactly over each step under the same hold
(Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC 1978):
with y = [z; f; Δ] and ẏ = F y over the step, the per-step weight is
W_d = ∫₀^dt e^{Fᵀs} W e^{Fs} ds, so Σ_k y_kᵀ W_d y_k equals J for the linear model
(its (z, f) cross terms become the DARE's cross weight). The weights keep their
units and meaning; the discrete cost is the continuous one, not a re-tuned one.
As dt → 0 the gain tends to ClippedLQR's (the tests state the error at dt = 0.01 s).

The force −K X is realised by the bounded (k_a, c_a) closest to it
(`actuator.realise_force`), as ClippedLQR does; with ``force_max`` (the fully active
force actuator) it is applied as it is, clipped to ±F_max.
"""

from __future__ import annotations

import numpy as np

from ..common.validation import InputError, require_positive
from ..roads.paper import PAPER_DT
from ..rollout.observations import STATE_V_B, STATE_V_W, STATE_X_B, STATE_X_R, STATE_X_W, layout
from ..vehicle.params import PAPER, QuarterCarParams
from .actuator import FeedbackLaw, realise_force
from .lqr import DiscreteLQ, discretise, dlqr, gain, lqr_weights

DEFAULT_PREVIEW = 50
"""Default preview length [samples]: 0.5 s at the paper's dt = 0.01 s (0.5 m at 1 m/s)."""


def relative_state(obs: np.ndarray) -> np.ndarray:
    """z = [d, ẋ_b, x_w − x_r, ẋ_w] from "state" (or "state-preview") observations, (n, 4)."""
    return np.stack([obs[:, STATE_X_B] - obs[:, STATE_X_W], obs[:, STATE_V_B],
                     obs[:, STATE_X_W] - obs[:, STATE_X_R], obs[:, STATE_V_W]], axis=-1)


def augmented(lq: DiscreteLQ, n_preview: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, Q, R, N) of X = [z; w] with w the N road increments ahead (module docstring)."""
    n = 4 + n_preview
    A = np.zeros((n, n))
    A[:4, :4] = lq.Phi
    B = np.zeros((n, 1))
    B[:4] = lq.Gamma
    Q = np.zeros((n, n))
    Q[:4, :4] = lq.Q
    N = np.zeros((n, 1))
    N[:4] = lq.N
    if n_preview:
        A[:4, 4:5] = lq.G
        A[4:-1, 5:] = np.eye(n_preview - 1)          # w_{k+1}[i] = w_k[i + 1]
        Q[:4, 4] = Q[4, :4] = lq.W[:4, 5]
        Q[4, 4] = lq.W[5, 5]
        N[4, 0] = lq.W[4, 5]
    return A, B, Q, lq.R.copy(), N


def preview_dare(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, N: np.ndarray,
                 n_plant: int = 4, n_preview: int | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(K, P) of the augmented problem: the plant's DARE, then the preview blocks exactly.

    The plant block P_zz solves the plant's own DARE (`solve_discrete_are` on
    (Φ, Γ, Q_zz, R, N_z)): the register does not act on it. The register is
    nilpotent (it empties in N steps), so N + 2 sweeps of the Riccati map from
    blkdiag(P_zz, 0) give the (z, w) and (w, w) blocks exactly: sweep i fixes the
    columns of preview sample i (`n_preview` samples per register, registers side by side:
    the plant's part of the state is the first `n_plant`). scipy's DARE on the whole
    augmented pencil is the same solution where it converges, but its eigenvalues at 0 and
    ∞ (from the shift) make it fail for some weights ("Failed to find a finite
    solution"), hence this route.
    """
    p = n_plant
    _, P_zz = dlqr(A[:p, :p], B[:p], Q[:p, :p], R, N[:p])
    P = np.zeros_like(Q)
    P[:p, :p] = P_zz
    n = A.shape[0] - p if n_preview is None else n_preview
    for _ in range(n + 2):
        K = gain(A, B, R, N, P)
        P = A.T @ P @ A - (A.T @ P @ B + N) @ K + Q
        P = 0.5 * (P + P.T)
        P[:p, :p] = P_zz
    return gain(A, B, R, N, P), P


def increments(preview: np.ndarray) -> np.ndarray:
    """Road increments Δ_{k+i} = p_{i+1} − p_i (p_0 = 0) from preview heights p, (n, N)."""
    return np.diff(preview, axis=-1, prepend=0.0)


class PreviewLQR(FeedbackLaw):
    """Discrete optimal preview LQR on the quarter car, realised within the actuator bounds.

    Parameters
    ----------
    params : QuarterCarParams
    n_preview : int
        Road samples ahead N (observation ``state-preview:N``; N = 0 reads "state").
    dt : float, [s]
        Control step the law is designed for (the rollout's dt).
    q_v, q_d, q_t, r : float
        ClippedLQR's continuous weights (default its tuned ones), see the module docstring.
    force_max : float, optional, [N]
        Drive the fully active force actuator u ∈ [−F_max, F_max] (one action, u/F_max),
        the force clipped to it; None = realise it with (k_a, c_a).
    """

    name = "preview-lqr"

    def __init__(self, params: QuarterCarParams = PAPER, n_preview: int = DEFAULT_PREVIEW,
                 dt: float = PAPER_DT, q_v: float | None = None, q_d: float | None = None,
                 q_t: float | None = None, r: float | None = None,
                 name: str | None = None, force_max: float | None = None) -> None:
        super().__init__(params, name)
        if int(n_preview) != n_preview or n_preview < 0:
            raise InputError(f"n_preview = {n_preview!r}: must be an integer >= 0")
        if force_max is not None:
            require_positive(force_max, "force_max")
            self.force_max = float(force_max)
        self.n_preview = int(n_preview)
        self.dt = float(dt)
        self.q_v, self.q_d, self.q_t, self.r = lqr_weights(q_v, q_d, q_t, r)
        self.observation = (f"state-preview:{self.n_preview}" if self.n_preview else "state")
        self.lq = discretise(params, self.dt, self.q_v, self.q_d, self.q_t, self.r)
        self.A, self.B, self.Q, self.R, self.N = augmented(self.lq, self.n_preview)
        self.K, self.P = preview_dare(self.A, self.B, self.Q, self.R, self.N)
        self._preview = (layout(self.observation)["preview"] if self.n_preview
                         else slice(0, 0))

    @property
    def K_z(self) -> np.ndarray:
        """Feedback gain on z, shape (1, 4)."""
        return self.K[:, :4]

    @property
    def K_w(self) -> np.ndarray:
        """Preview gains on the road increments ahead [N/m], shape (1, N)."""
        return self.K[:, 4:]

    def gains(self) -> dict[str, float]:
        return {"q_v": self.q_v, "q_d": self.q_d, "q_t": self.q_t, "r": self.r,
                "n_preview": self.n_preview}

    def augmented_state(self, obs: np.ndarray) -> np.ndarray:
        """X = [z, w] from the observations, (n, 4 + N)."""
        obs = np.asarray(obs, dtype=np.float64)
        return np.concatenate([relative_state(obs), increments(obs[:, self._preview])], axis=1)

    def desired_force(self, obs: np.ndarray) -> np.ndarray:
        """f_a = −K X [N]."""
        return -(self.augmented_state(obs) @ self.K.T)[:, 0]

    def actuator(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = obs[:, STATE_X_B] - obs[:, STATE_X_W]
        d_dot = obs[:, STATE_V_B] - obs[:, STATE_V_W]
        return realise_force(self.desired_force(obs), d, d_dot, self.params)
