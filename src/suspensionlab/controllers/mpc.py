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
once, warm-started each step (`preview_qp.PreviewQP`, the one QP of this module and of
`CarMPC`).

**Solve time** (defaults H = 50, N = 50, eps 1e-5; one car on the paper hump, 1000
steps × 3 runs, ``python benchmarks/mpc_timing.py``, 2-core Xeon VM, load average ≈ 2.2
from other sessions): median 0.39 ms, 99th percentile 0.83 ms, max 5.6 ms per OSQP solve;
about 1.1 ms per step for the whole loop. H = 20: median 0.11 ms, p99 0.20 ms. Real
time at dt = 10 ms on this machine, with margin; see BENCHMARKS.md.

**Without the terminal cost** the first move tends to the preview LQR's only slowly with
H: the LQR's closed loop has a mode of spectral radius 0.9996 per step (q_t = 0 leaves
the tyre deflection nearly unweighted), so at H = 200 and 400 the first move still differs
by 1.5 % and 1.3 % (of the largest force) on random states (tests/test_mpc.py).

**On the half and full car** (`CarMPC`) the prediction model and cost are the car preview
LQR's (`car_preview_lqr`: every wheel's road ahead, CarLQR's cost), the moves are the C
corner forces of each step, each corner's box is its own actuator's achievable interval at
its measured deflection and rate (or ±F_max), and the stroke bounds every corner's
predicted deflection, the road's own rise over the horizon included (`preview_qp`).
"""

from __future__ import annotations

import numpy as np

from ..common.validation import InputError, require_positive
from ..roads.paper import PAPER_DT
from ..rollout.observations import STATE_V_B, STATE_V_W, STATE_X_B, STATE_X_W
from ..vehicle.params import PAPER, QuarterCarParams
from .actuator import FeedbackLaw, achievable_force_range, realise_force
from .car_preview_lqr import CarPreviewLQR
from .per_corner import force_boxes
from .preview_lqr import DEFAULT_PREVIEW, PreviewLQR
from .preview_qp import F_SCALE, PreviewQP, SolvesQP  # noqa: F401  (public here too)


class MPC(SolvesQP, FeedbackLaw):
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
        self.lqr = lqr = PreviewLQR(params, n_preview, dt, q_v, q_d, q_t, r)
        self.observation = lqr.observation
        d_x = np.zeros((1, lqr.A.shape[0]))
        d_x[0, 0] = 1.0                                   # z[0] = d
        self.qp = PreviewQP(lqr.A, lqr.B, lqr.Q, lqr.R, lqr.N, lqr.P if terminal else None,
                            d_x, None, 4, lqr.n_preview, self.horizon, self.stroke,
                            self.stroke_penalty, self.eps)

    def gains(self) -> dict[str, float]:
        return {**self.lqr.gains(), "horizon": self.horizon, "stroke": self.stroke}

    def desired_force(self, obs: np.ndarray) -> np.ndarray:
        """The first move f_0 [N] of each car's QP."""
        obs = np.asarray(obs, dtype=np.float64)
        if self.force_max is not None:                       # the force actuator's box
            f_hi = np.full((obs.shape[0], 1), self.force_max)
            f_lo = -f_hi
        else:
            d = obs[:, STATE_X_B] - obs[:, STATE_X_W]
            f_lo, f_hi = achievable_force_range(d, obs[:, STATE_V_B] - obs[:, STATE_V_W],
                                                self.params)
            f_lo, f_hi = f_lo[:, None], f_hi[:, None]
        box = (f_lo, f_hi) if self.bounded else (None, None)
        return self.qp.first_moves(self.lqr.augmented_state(obs), *box,
                                   hold=self.hold_bounds)[:, 0]

    def actuator(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = obs[:, STATE_X_B] - obs[:, STATE_X_W]
        d_dot = obs[:, STATE_V_B] - obs[:, STATE_V_W]
        return realise_force(self.desired_force(obs), d, d_dot, self.params)


class CarMPC(SolvesQP, CarPreviewLQR):
    """Linear preview MPC on a half or full car, solved with OSQP each step (module
    docstring); each corner's first move realised as `CarLQR` realises its force.

    Parameters
    ----------
    vehicle : VehicleModel
        A half or full car; its ``force_max`` picks the actuator.
    horizon, n_preview, dt, q_v, q_d, q_t, r, stroke, stroke_penalty, terminal, bounded,
    hold_bounds, eps : as `MPC`.
    """

    name = "mpc"

    def __init__(self, vehicle, horizon: int = 50, n_preview: int = DEFAULT_PREVIEW,
                 dt: float = PAPER_DT, q_v: float | None = None, q_d: float | None = None,
                 q_t: float | None = None, r: float | None = None, stroke: float = 0.15,
                 stroke_penalty: float = 1e2, terminal: bool = True, bounded: bool = True,
                 hold_bounds: bool = True, eps: float = 1e-5) -> None:
        if int(horizon) != horizon or horizon < 1:
            raise InputError(f"horizon = {horizon!r}: must be an integer >= 1")
        require_positive(stroke, "stroke")
        require_positive(eps, "eps")
        super().__init__(vehicle, n_preview, dt, q_v, q_d, q_t, r)
        self.horizon, self.stroke = int(horizon), float(stroke)
        self.bounded, self.hold_bounds = bool(bounded), bool(hold_bounds)
        S, n = vehicle.n_states, self.n_preview
        plant = self.plant
        d_x = np.zeros((self.C, self.A.shape[0]))
        d_x[:, :S] = plant.deflection
        self.qp = PreviewQP(self.A, self.B, self.Q, self.R, self.N,
                            self.P if terminal else None, d_x, plant.deflection @ self.eq,
                            S, n, self.horizon, self.stroke, stroke_penalty, eps)

    def gains(self) -> dict[str, float]:
        return {**super().gains(), "horizon": self.horizon, "stroke": self.stroke}

    def desired_force(self, obs: np.ndarray) -> np.ndarray:
        """The first moves f_0 (n, C) [N] of each car's QP."""
        obs = np.asarray(obs, dtype=np.float64)
        f_lo, f_hi = force_boxes(obs[:, self._state], self.vehicle, self.corners)
        box = (f_lo, f_hi) if self.bounded else (None, None)
        return self.qp.first_moves(self.augmented_state(obs), *box,
                                   x_r=obs[:, self._x_r], hold=self.hold_bounds)
