"""Linear MPC with road preview on the seed's actuator: one OSQP quadratic program per step.

Prediction model and cost are the preview LQR's (`preview_lqr`): the ZOH quarter car in
z = [d, ẋ_b, x_w − x_r, ẋ_w] with the previewed road increments as the augmented state
X = [z; w], and ClippedLQR's continuous cost integrated exactly over each step. Over a
horizon of H steps, with the force sequence f_0..f_{H−1} as decision variables (the
condensed form: X_i = Aⁱ X_0 + Σ_j A^{i−1−j} B f_j), each step solves

    min  Σ_{i<H} X_iᵀQX_i + 2X_iᵀN f_i + R f_i²  +  X_Hᵀ P X_H  +  ρ Σ (ε_i/s_max)²
    s.t. f_min(d_0, ḋ_0) ≤ f_i ≤ f_max(d_0, ḋ_0),       i = 0..H−1,
         |d_i| ≤ s_max + ε_i,  ε_i ≥ 0,                  i = 1..H,

with P the preview LQR's Riccati solution (``terminal=True``; so with inactive
constraints the first move is the preview LQR's for any H) or none.

**The actuator as state-dependent bounds.** The bounded spring and damper can give only
−k_a·d − c_a·ḋ, an interval at the current (d, ḋ) (`actuator.achievable_force_range`).
That interval, computed at the measured state of the step, is *held over the horizon*
as a box on every f_i: exact for f_0, an approximation for the later moves (the true
interval moves with the predicted (d, ḋ), which would make the problem non-convex).
The move f_0 is realised by `actuator.realise_force`, as ClippedLQR does. With the fully
active force actuator (``force_max``) the box is the plain ±F_max on every move, exact
over the horizon, and f_0 is applied as it is (clipped to the box against the solver's
tolerance).
``hold_bounds=False`` bounds f_0 only; ``bounded=False`` drops the box (tests).

**Stroke.** |x_b − x_w| ≤ s_max on the predicted states, softened by slacks ε_i
(quadratic and linear penalty) so the QP is always feasible.

**Solver.** OSQP (Stellato et al., Math. Prog. Comp. 2020), one solver per car, set up
once (the Hessian and constraint matrix do not change), then per step only q, l, u are
updated and the solution is warm-started from the previous one shifted by a step.
Forces are scaled by 1 kN and the cost by its Hessian's mean diagonal.

**Solve time** (defaults H = 50, N = 50, eps 1e-5; one car on the paper hump, 1000
steps × 3 runs, ``python benchmarks/mpc_timing.py``, 2-core Xeon VM, load average ≈ 2.2
from other sessions): median 0.39 ms, 99th percentile 0.83 ms, max 5.6 ms per OSQP solve;
about 1.1 ms per step for the whole loop. H = 20: median 0.11 ms, p99 0.20 ms. Real
time at dt = 10 ms on this machine, with margin; see BENCHMARKS.md.

**Without the terminal cost** the first move tends to the preview LQR's only slowly with
H: the LQR's closed loop has a mode of spectral radius 0.9996 per step (q_t = 0 leaves
the tyre deflection nearly unweighted), so at H = 200 and 400 the first move still differs
by 1.5 % and 1.3 % (of the largest force) on random states (tests/test_mpc.py).
"""

from __future__ import annotations

import time

import numpy as np

from ..common.validation import InputError, require_positive
from ..roads.paper import PAPER_DT
from ..rollout.observations import STATE_V_B, STATE_V_W, STATE_X_B, STATE_X_W
from ..vehicle.params import PAPER, QuarterCarParams
from .actuator import FeedbackLaw, achievable_force_range, realise_force
from .preview_lqr import DEFAULT_PREVIEW, PreviewLQR

F_SCALE = 1000.0
"""Force unit of the decision variables [N]."""


class MPC(FeedbackLaw):
    """Linear preview MPC on the quarter car, solved with OSQP each step.

    Parameters
    ----------
    params : QuarterCarParams
    horizon : int
        Prediction horizon H [steps].
    n_preview : int
        Road samples ahead N (observation ``state-preview:N``, or "state" for 0).
    dt : float, [s]
        Control step.
    q_v, q_d, q_t, r : float
        ClippedLQR's continuous weights (default its tuned ones).
    stroke : float, [m]
        s_max of the soft stroke constraint.
    stroke_penalty : float
        ρ, the weight of (ε/s_max)² relative to the normalised cost (also the linear weight).
    terminal : bool
        Add the preview LQR's X_HᵀPX_H.
    bounded, hold_bounds : bool
        The achievable-force box on the moves: on all of them (default), on f_0 only, none.
    eps : float
        OSQP's absolute and relative tolerance.
    force_max : float, optional, [N]
        The fully active force actuator u ∈ [−F_max, F_max] (one action, u/F_max): the
        moves get the plain box |f_i| <= F_max, exact over the whole horizon (`bounded`
        still switches it off); None = the seed's (k_a, c_a), its state-dependent box.
    """

    name = "mpc"

    def __init__(self, params: QuarterCarParams = PAPER, horizon: int = 50,
                 n_preview: int = DEFAULT_PREVIEW, dt: float = PAPER_DT,
                 q_v: float | None = None, q_d: float | None = None, q_t: float | None = None,
                 r: float | None = None, stroke: float = 0.15, stroke_penalty: float = 1e2,
                 terminal: bool = True, bounded: bool = True, hold_bounds: bool = True,
                 eps: float = 1e-5, name: str | None = None,
                 force_max: float | None = None) -> None:
        super().__init__(params, name)
        if force_max is not None:
            require_positive(force_max, "force_max")
            self.force_max = float(force_max)
        if int(horizon) != horizon or horizon < 1:
            raise InputError(f"horizon = {horizon!r}: must be an integer >= 1")
        require_positive(stroke, "stroke")
        require_positive(eps, "eps")
        self.horizon, self.stroke, self.stroke_penalty = int(horizon), float(stroke), float(
            stroke_penalty)
        self.terminal, self.bounded, self.hold_bounds = bool(terminal), bool(bounded), bool(
            hold_bounds)
        self.eps = float(eps)
        self.lqr = PreviewLQR(params, n_preview, dt, q_v, q_d, q_t, r)
        self.observation = self.lqr.observation
        self._build()
        self.reset(1)

    def gains(self) -> dict[str, float]:
        return {**self.lqr.gains(), "horizon": self.horizon, "stroke": self.stroke}

    def _build(self) -> None:
        """Condensed prediction and the constant QP matrices."""
        import scipy.sparse as sp  # here: the registry imports this module

        A, B, Q, R, N = self.lqr.A, self.lqr.B, self.lqr.Q, self.lqr.R, self.lqr.N
        H, n = self.horizon, A.shape[0]
        Sx = np.zeros(((H + 1) * n, n))           # X_i = Sx_i X_0 + Su_i F
        Su = np.zeros(((H + 1) * n, H))
        Sx[:n] = np.eye(n)
        for i in range(H):
            Sx[(i + 1) * n:(i + 2) * n] = A @ Sx[i * n:(i + 1) * n]
            Su[(i + 1) * n:(i + 2) * n] = A @ Su[i * n:(i + 1) * n]
            Su[(i + 1) * n:(i + 2) * n, i:i + 1] += B
        Xs = Sx.reshape(H + 1, n, n)[:H]                 # stage blocks i = 0..H−1
        Us = Su.reshape(H + 1, n, H)[:H]
        QU = np.einsum("nm,imb->inb", Q, Us)
        NU = np.einsum("n,inb->ib", N[:, 0], Us)             # Nᵀ X_i's F part, row i
        Hq = np.einsum("ina,inb->ab", Us, QU) + NU + NU.T + R[0, 0] * np.eye(H)
        Lq = np.einsum("inb,inm->bm", QU, Xs) + np.einsum("n,inm->im", N[:, 0], Xs)
        if self.terminal:
            UH, XH = Su[H * n:], Sx[H * n:]
            Hq = Hq + UH.T @ self.lqr.P @ UH
            Lq = Lq + UH.T @ self.lqr.P @ XH
        Hq = 0.5 * (Hq + Hq.T) * F_SCALE**2
        Lq = Lq * F_SCALE
        self._cost_scale = float(np.mean(np.diag(Hq)))
        self._Hq, self._Lq = Hq / self._cost_scale, Lq / self._cost_scale
        rows = np.arange(1, H + 1) * n                       # d_i = X_i[0], i = 1..H
        self._Dx, self._Du = Sx[rows], Su[rows] * F_SCALE / self.stroke   # in units of s_max
        rho = self.stroke_penalty
        P = sp.block_diag([sp.csc_matrix(2.0 * self._Hq), sp.identity(H) * 2.0 * rho],
                          format="csc")
        self._q_slack = np.full(H, rho)
        I_h, Z = sp.identity(H), sp.csc_matrix((H, H))
        Du = sp.csc_matrix(self._Du)
        self._A = sp.bmat([[I_h, Z], [Du, -I_h], [Du, I_h], [Z, I_h]], format="csc")
        self._P = sp.triu(P, format="csc")

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        """One OSQP solver per car, set up once; clears the timing and status logs."""
        import osqp

        H = self.horizon
        self._solvers = []
        q0 = np.concatenate([np.zeros(H), self._q_slack])
        inf = np.full(H, np.inf)
        l0 = np.concatenate([-inf, -inf, -np.ones(H), np.zeros(H)])
        u0 = np.concatenate([inf, np.ones(H), inf, inf])
        # OSQP 1.x renamed warm_start/polish and added solve(raise_error=...).
        self._v1 = int(str(getattr(osqp, "__version__", "1")).split(".")[0]) >= 1
        names = ("warm_starting", "polishing") if self._v1 else ("warm_start", "polish")
        settings = {"eps_abs": self.eps, "eps_rel": self.eps, "verbose": False,
                    names[0]: True, names[1]: False}
        for _ in range(n):
            s = osqp.OSQP()
            s.setup(self._P, q0, self._A, l0, u0, **settings)
            self._solvers.append(s)
        self._last = [None] * n
        self.solve_times: list[float] = []
        """Wall time of each OSQP solve [s]."""
        self.solve_cpu_times: list[float] = []
        """CPU time of this thread in each OSQP solve [s] (on a busy machine the wall time's
        tail is the scheduler's time slices, not the solver)."""
        self.statuses: list[str] = []
        """OSQP's status of each solve."""

    def desired_force(self, obs: np.ndarray) -> np.ndarray:
        """The first move f_0 [N] of each car's QP."""
        obs = np.asarray(obs, dtype=np.float64)
        if len(self._solvers) != obs.shape[0]:
            self.reset(obs.shape[0])
        X0 = self.lqr.augmented_state(obs)
        if self.force_max is not None:                       # the force actuator's box
            f_hi = np.full(obs.shape[0], self.force_max)
            f_lo = -f_hi
        else:
            d = obs[:, STATE_X_B] - obs[:, STATE_X_W]
            f_lo, f_hi = achievable_force_range(d, obs[:, STATE_V_B] - obs[:, STATE_V_W],
                                                self.params)
        H = self.horizon
        out = np.empty(obs.shape[0])
        for k, solver in enumerate(self._solvers):
            q = np.concatenate([2.0 * self._Lq @ X0[k], self._q_slack])
            lo, hi = np.full(H, -np.inf), np.full(H, np.inf)
            if self.bounded:
                m = H if self.hold_bounds else 1
                lo[:m], hi[:m] = f_lo[k] / F_SCALE, f_hi[k] / F_SCALE
            free = self._Dx @ X0[k] / self.stroke
            inf = np.full(H, np.inf)
            l = np.concatenate([lo, -inf, -1.0 - free, np.zeros(H)])
            u = np.concatenate([hi, 1.0 - free, inf, inf])
            solver.update(q=q, l=l, u=u)
            if self._last[k] is not None:
                x = self._last[k]
                solver.warm_start(x=np.concatenate([x[1:H], x[H - 1:H], x[H + 1:], [0.0]]))
            t0, c0 = time.perf_counter(), time.thread_time()
            res = solver.solve(raise_error=False) if self._v1 else solver.solve()
            self.solve_times.append(time.perf_counter() - t0)
            self.solve_cpu_times.append(time.thread_time() - c0)
            self.statuses.append(res.info.status)
            x = res.x
            if x is None or not np.all(np.isfinite(x)):
                x = np.zeros(2 * H)
            self._last[k] = x
            out[k] = np.clip(x[0] * F_SCALE, f_lo[k], f_hi[k]) if self.bounded else (
                x[0] * F_SCALE)
        return out

    def actuator(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = obs[:, STATE_X_B] - obs[:, STATE_X_W]
        d_dot = obs[:, STATE_V_B] - obs[:, STATE_V_W]
        return realise_force(self.desired_force(obs), d, d_dot, self.params)
