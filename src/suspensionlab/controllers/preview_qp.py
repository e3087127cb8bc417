"""The preview MPC's quadratic program, condensed, and its OSQP solvers: one per car.

For the discrete preview model of a preview LQR (`preview_lqr.PreviewLQR` on the quarter
car, `car_preview_lqr.CarPreviewLQR` on a car): X_{i+1} = A X_i + B f_i with the force of
each of the C corners f_i ∈ R^C, and the per-step cost X_iᵀQX_i + 2X_iᵀN f_i + f_iᵀR f_i,
the moves F = [f_0; …; f_{H−1}] (step-major) are the decision variables (the condensed form:
X_i = Aⁱ X_0 + Σ_j A^{i−1−j} B f_j) of

    min  Σ_{i<H} (stage cost)  +  X_Hᵀ P X_H  +  ρ Σ (ε_{i,c}/s_max)² + ρ Σ ε_{i,c}/s_max
    s.t. f_lo,c ≤ f_{i,c} ≤ f_hi,c,                       i = 0..H−1 (or i = 0 only),
         |d_{i,c}| ≤ s_max + ε_{i,c},  ε_{i,c} ≥ 0,        i = 1..H,

P the preview LQR's Riccati solution (or none). The deflection of corner c at step i is
d_i = D_X X_i + D_r·x_r,i: D_X reads it off the model's state and D_r (cars: the static
deflection a road height under the wheels leaves, nonzero for a full car's warp) adds the
road height x_r,i = x_r,0 + Σ_{j<i} Δ_j, its increments read from the preview registers
(zero beyond them). The box [f_lo, f_hi] per car and corner is given at each solve (the
seed's actuator: its achievable interval at the measured state, held over the horizon;
the force actuator: ±F_max). Forces are scaled by 1 kN and the cost by its Hessian's mean
diagonal; each solver is set up once (the Hessian and the constraint matrix do not change),
then per step only q, l, u are updated and the solution is warm-started from the previous
one shifted by a step.
"""

from __future__ import annotations

import time

import numpy as np

F_SCALE = 1000.0
"""Force unit of the decision variables [N]."""


class PreviewQP:
    """The condensed preview QP of one discrete preview model (module docstring).

    Parameters
    ----------
    A, B, Q, R, N : ndarray
        The preview model and its per-step cost: (n, n), (n, C), (n, n), (C, C), (n, C).
    P : ndarray or None
        Terminal weight (n, n), or None.
    D_X : ndarray, (C, n)
        Each corner's deflection as a row over X.
    D_r : ndarray or None, (C, C)
        Each corner's deflection per road height under each wheel (None: none).
    n_plant, n_preview : int
        X = [plant (n_plant); C registers of n_preview increments], for D_r's road heights.
    horizon, stroke, stroke_penalty, eps : see `mpc.MPC`.
    """

    def __init__(self, A, B, Q, R, N, P, D_X, D_r, n_plant: int, n_preview: int,
                 horizon: int, stroke: float, stroke_penalty: float, eps: float) -> None:
        import scipy.sparse as sp  # here: the registry imports this module

        H, n, C = int(horizon), A.shape[0], B.shape[1]
        self.H, self.C, self.stroke, self.eps = H, C, float(stroke), float(eps)
        HC = H * C
        Sx = np.zeros(((H + 1) * n, n))                  # X_i = Sx_i X_0 + Su_i F
        Su = np.zeros(((H + 1) * n, HC))
        Sx[:n] = np.eye(n)
        for i in range(H):
            Sx[(i + 1) * n:(i + 2) * n] = A @ Sx[i * n:(i + 1) * n]
            Su[(i + 1) * n:(i + 2) * n] = A @ Su[i * n:(i + 1) * n]
            Su[(i + 1) * n:(i + 2) * n, i * C:(i + 1) * C] += B
        Xs = Sx.reshape(H + 1, n, n)[:H]                 # stage blocks i = 0..H−1
        Us = Su.reshape(H + 1, n, HC)[:H]
        QU = np.einsum("nm,imb->inb", Q, Us)
        NU = np.einsum("nc,inb->icb", N, Us).reshape(HC, HC)     # rows of Nᵀ X_i's F part
        Hq = np.einsum("ina,inb->ab", Us, QU) + NU + NU.T + np.kron(np.eye(H), R)
        Lq = (np.einsum("inb,inm->bm", QU, Xs)
              + np.einsum("nc,inm->icm", N, Xs).reshape(HC, n))
        if P is not None:
            UH, XH = Su[H * n:], Sx[H * n:]
            Hq = Hq + UH.T @ P @ UH
            Lq = Lq + UH.T @ P @ XH
        Hq = 0.5 * (Hq + Hq.T) * F_SCALE**2
        Lq = Lq * F_SCALE
        scale = float(np.mean(np.diag(Hq)))
        self._Hq, self._Lq = Hq / scale, Lq / scale
        Dx = np.einsum("cn,inm->icm", D_X, Sx.reshape(H + 1, n, n)[1:])
        Du = np.einsum("cn,inb->icb", D_X, Su.reshape(H + 1, n, HC)[1:])
        self._D_r = None if D_r is None else np.asarray(D_r, dtype=np.float64)
        if self._D_r is not None and n_preview:          # the road's rise over the horizon
            for i in range(1, H + 1):
                cum = np.zeros((C, n))
                for c in range(C):
                    o = n_plant + c * n_preview
                    cum[c, o:o + min(i, n_preview)] = 1.0
                Dx[i - 1] += self._D_r @ cum
        self._Dx = Dx.reshape(HC, n)
        rho = float(stroke_penalty)
        Pm = sp.block_diag([sp.csc_matrix(2.0 * self._Hq), sp.identity(HC) * 2.0 * rho],
                           format="csc")
        self._q_slack = np.full(HC, rho)
        I_h, Z = sp.identity(HC), sp.csc_matrix((HC, HC))
        Dus = sp.csc_matrix(Du.reshape(HC, HC) * F_SCALE / self.stroke)   # units of s_max
        self._A = sp.bmat([[I_h, Z], [Dus, -I_h], [Dus, I_h], [Z, I_h]], format="csc")
        self._P = sp.triu(Pm, format="csc")
        self.reset(1)

    def reset(self, n: int) -> None:
        """One OSQP solver per car, set up once; clears the timing and status logs."""
        import osqp

        HC = self.H * self.C
        q0 = np.concatenate([np.zeros(HC), self._q_slack])
        inf = np.full(HC, np.inf)
        l0 = np.concatenate([-inf, -inf, -np.ones(HC), np.zeros(HC)])
        u0 = np.concatenate([inf, np.ones(HC), inf, inf])
        # OSQP 1.x renamed warm_start/polish and added solve(raise_error=...).
        self._v1 = int(str(getattr(osqp, "__version__", "1")).split(".")[0]) >= 1
        names = ("warm_starting", "polishing") if self._v1 else ("warm_start", "polish")
        settings = {"eps_abs": self.eps, "eps_rel": self.eps, "verbose": False,
                    names[0]: True, names[1]: False}
        self.solvers = []
        for _ in range(n):
            s = osqp.OSQP()
            s.setup(self._P, q0, self._A, l0, u0, **settings)
            self.solvers.append(s)
        self.last: list[np.ndarray | None] = [None] * n
        """Each car's last solution [F; ε] (F in units of `F_SCALE`)."""
        self.solve_times: list[float] = []
        """Wall time of each OSQP solve [s]."""
        self.solve_cpu_times: list[float] = []
        """CPU time of this thread in each OSQP solve [s] (on a busy machine the wall time's
        tail is the scheduler's time slices, not the solver)."""
        self.statuses: list[str] = []
        """OSQP's status of each solve."""

    def first_moves(self, X0: np.ndarray, f_lo: np.ndarray | None, f_hi: np.ndarray | None,
                    x_r: np.ndarray | None = None, hold: bool = True) -> np.ndarray:
        """f_0 (n, C) [N] of each car's QP from its X_0 (n, dim), the box (n, C) (None:
        unbounded; `hold` on every move, else on f_0 only) and the road heights under the
        wheels (n, C) for `D_r`; f_0 is clipped to the box against the solver's tolerance."""
        n_cars = X0.shape[0]
        if len(self.solvers) != n_cars:
            self.reset(n_cars)
        H, C = self.H, self.C
        HC = H * C
        inf = np.full(HC, np.inf)
        out = np.empty((n_cars, C))
        for k, solver in enumerate(self.solvers):
            q = np.concatenate([2.0 * self._Lq @ X0[k], self._q_slack])
            lo, hi = -inf.copy(), inf.copy()
            if f_lo is not None:
                m = H if hold else 1
                lo[:m * C] = np.tile(f_lo[k] / F_SCALE, m)
                hi[:m * C] = np.tile(f_hi[k] / F_SCALE, m)
            free = self._Dx @ X0[k]
            if self._D_r is not None and x_r is not None:
                free = free + np.tile(self._D_r @ x_r[k], H)
            free = free / self.stroke
            l = np.concatenate([lo, -inf, -1.0 - free, np.zeros(HC)])
            u = np.concatenate([hi, 1.0 - free, inf, inf])
            solver.update(q=q, l=l, u=u)
            if self.last[k] is not None:
                x = self.last[k]
                solver.warm_start(x=np.concatenate([x[C:HC], x[HC - C:HC], x[HC + C:],
                                                    np.zeros(C)]))
            t0, c0 = time.perf_counter(), time.thread_time()
            res = solver.solve(raise_error=False) if self._v1 else solver.solve()
            self.solve_times.append(time.perf_counter() - t0)
            self.solve_cpu_times.append(time.thread_time() - c0)
            self.statuses.append(res.info.status)
            x = res.x
            if x is None or not np.all(np.isfinite(x)):
                x = np.zeros(2 * HC)
            self.last[k] = x
            f = x[:C] * F_SCALE
            out[k] = f if f_lo is None else np.clip(f, f_lo[k], f_hi[k])
        return out


class SolvesQP:
    """A law that solves a `PreviewQP` (``self.qp``) each step: its reset and solver logs."""

    qp: PreviewQP

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        """One OSQP solver per car, set up once; clears the timing and status logs."""
        self.qp.reset(n)

    @property
    def solve_times(self) -> list[float]:
        """Wall time of each OSQP solve [s]."""
        return self.qp.solve_times

    @property
    def solve_cpu_times(self) -> list[float]:
        """CPU time of this thread in each OSQP solve [s]."""
        return self.qp.solve_cpu_times

    @property
    def statuses(self) -> list[str]:
        """OSQP's status of each solve."""
        return self.qp.statuses
