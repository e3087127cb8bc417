"""The quarter car's closed loop in torch, differentiable through a policy: one batched episode.

Same equations and integration as `rollout.Rollout` on the seed's quarter car (the setting
(k_a, c_a) held over each 0.01 s step, the road height held over it, ``n_int`` classical
RK4 steps per step), built from `vehicle.quarter_car.derivative`: with (K, C) held, the
equations are affine in the state, ṡ = A(K, C)·s + b·f_r with f_r = k_w·x_r, and A is
affine in K and C. Its matrices are read off `derivative` once (`CarMatrices`), and one
RK4 step of length h is then exactly the matrix map

    s' = M·s + g·f_r,   M = I + hA·P,   g = h·P·b,   P = I + hA/2·(I + hA/3·(I + hA/4))

(RK4 applied to a linear system with a held input; the same numbers as the stage-by-stage
kernel to rounding, tests/test_apg.py). The true-time ẍ_b of each internal step is
`vehicle.quarter_car.midpoint_a_b` (ẍ_b at the step's cubic Hermite midpoint), which for
the linear model is u·s + w·s' with u, w rows of A read the same way; the seed-sampled
ẍ_b is ẍ_b at t_k with step k's setting, A₂·s_k.

The observation is laid out as `rollout.observations.build` lays it out (``paper``,
``state``, ``preview:N``, ``state-preview:N``; the ideal preview, one control step
apart: p_j = x_r(t + j·dt) − x_r(t) on the road grid, the last height held past the road's
end as `RoadProfile.sample` does). Autograd through `episode` gives the exact gradient of
the discrete closed loop's metrics with respect to the policy's weights (backpropagation
through time; no critic, no noise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ...common.validation import InputError
from ...rollout import observations
from ...vehicle.params import QuarterCarParams
from ...vehicle.quarter_car import derivative, internal_steps


@dataclass(frozen=True)
class CarMatrices:
    """The quarter car's linear equations ṡ = (A₀ + K·E_K + C·E_C)·s + b·f_r, read off
    `vehicle.quarter_car.derivative` (float64 torch tensors), and its integration grid."""

    params: QuarterCarParams
    dt: float
    """Control step [s]."""
    n_int: int
    """RK4 steps per control step (the road held over the whole step: m = 1)."""
    h: float
    """Internal RK4 step dt / n_int [s]."""
    A0: torch.Tensor
    """(4, 4): A at K = C = 0 [1/s, 1/s²]."""
    EK: torch.Tensor
    """(4, 4): ∂A/∂K [1/(kg)]."""
    EC: torch.Tensor
    """(4, 4): ∂A/∂C [1/(kg)]."""
    b: torch.Tensor
    """(4,): ∂ṡ/∂f_r [1/kg]."""

    @classmethod
    def of(cls, params: QuarterCarParams, dt: float) -> CarMatrices:
        """Read the matrices off `derivative` (exact: it is affine in s, K, C and f_r)."""
        p = params
        if p.nonlinear.active:
            raise InputError(f"nonlinear = {p.nonlinear}: the differentiable closed loop "
                             "needs the linear plant (every nonlinear term off)")
        if p.c_w != 0:
            raise InputError(f"c_w = {p.c_w}: the differentiable closed loop holds the road "
                             "height over a step and has no tyre damping term (c_w = 0)")

        def f(s, K, C, f_r):
            return np.array(derivative(s[0], s[1], s[2], s[3], K, C, f_r, p.m_b, p.m_w,
                                       p.k_w, p.c_w), dtype=np.float64)

        eye, zero = np.eye(4), np.zeros(4)

        def mat(K, C):
            return np.stack([f(eye[i], K, C, 0.0) - f(zero, K, C, 0.0) for i in range(4)], 1)

        A0 = mat(0.0, 0.0)
        b = f(zero, 0.0, 0.0, 1.0)
        if b[2] != 0:
            raise InputError("the road force must not act on the body directly (b₂ = 0)")
        n_int = internal_steps(dt, 1)
        as_t = lambda a: torch.tensor(a, dtype=torch.float64)  # noqa: E731
        return cls(p, float(dt), n_int, dt / n_int, as_t(A0), as_t(mat(1.0, 0.0) - A0),
                   as_t(mat(0.0, 1.0) - A0), as_t(b))

    def maps(self, K: torch.Tensor, C: torch.Tensor):
        """Per car (n,): the RK4 step's M (n, 4, 4) and g (n, 4), the true-time rows u, w
        (n, 4) (ẍ_b at the step's middle = u·s + w·s'), and A₂ (n, 4) (ẍ_b = A₂·s)."""
        h = self.h
        hA = h * (self.A0 + K[:, None, None] * self.EK + C[:, None, None] * self.EC)
        eye = torch.eye(4, dtype=hA.dtype)
        P = eye + _mm(hA / 2, eye + _mm(hA / 3, eye + hA / 4))
        M = eye + _mm(hA, P)
        g = h * (P * self.b).sum(2)
        A2 = hA[:, 2, :] / h
        A2A = (A2[:, :, None] * hA).sum(1) / h
        q = h / 8.0
        return M, g, 0.5 * A2 + q * A2A, 0.5 * A2 - q * A2A, A2


def _mm(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Batched 4 × 4 products x @ y, (n, 4, 4), as a broadcast sum (torch's bmm is slow for
    many tiny matrices on the CPU)."""
    return (x[:, :, :, None] * y[:, None, :, :]).sum(2)


def setting(action: torch.Tensor, params: QuarterCarParams) -> tuple[torch.Tensor, torch.Tensor]:
    """(c_a, k_a) [N·s/m, N/m] of actions in [−1, 1] (n, 2), as `vehicle.params.setting_of`
    (clipped; a0 → damping, a1 → stiffness, each side of 0 to its own bound)."""
    p = params
    a = action.clamp(-1.0, 1.0)
    a0, a1 = a[:, 0], a[:, 1]
    c_a = torch.where(a0 > 0, p.c_a_max * a0, -p.c_a_min * a0)
    k_a = torch.where(a1 > 0, p.k_a_max * a1, -p.k_a_min * a1)
    return c_a, k_a


@dataclass
class Episode:
    """What one batched episode recorded (float64 tensors, on the autograd graph)."""

    v_b: torch.Tensor
    """(n, T): ẋ_b at t_k [m/s] (as `SimulationRecord.v_b`)."""
    a_b: torch.Tensor
    """(n, T, n_int): true-time ẍ_b [m/s²] (as `SimulationRecord.a_b_dense`)."""
    a_b_sampled: torch.Tensor
    """(n, T): seed-sampled ẍ_b at t_k with step k's setting [m/s²] (`SimulationRecord.a_b`)."""
    deflection: torch.Tensor
    """(n, T): x_b − x_w at t_k [m]."""


def episode(actor, heights: torch.Tensor, observation: str, car: CarMatrices, steps: int,
            float32_obs: bool = False) -> Episode:
    """Drive `actor` (obs (n, d) → action (n, 2) in [−1, 1]) over n roads for `steps` steps.

    Parameters
    ----------
    actor : callable
        A torch module or function on float64 observations; None drives passive.
    heights : Tensor, shape (n, steps + N + 1)
        Road heights at the control instants, x_r(k·dt), k = 0..steps + N, N the
        observation's preview length (`rollout.simulate.road_inputs` with ``preview=N``).
    observation : str
        The actor's observation set (`rollout.observations`).
    car : CarMatrices
    steps : int
        Control steps T.
    float32_obs : bool
        Round the observation to float32 before the actor, as `MLPPolicy.act` does (for
        comparing with the numpy policy; no effect on the gradient's path).

    Returns
    -------
    Episode
    """
    kind, n_ahead = observations.parse(observation)
    if heights.ndim != 2 or heights.shape[1] < steps + n_ahead + 1:
        raise InputError(f"heights of shape {tuple(heights.shape)}: need (n, >= "
                         f"{steps + n_ahead + 1}) for {steps} steps and {n_ahead} samples ahead")
    p, dt = car.params, car.dt
    n = heights.shape[0]
    zero = torch.zeros(n, dtype=torch.float64)
    x0 = heights[:, 0]
    s = torch.stack([x0, x0, zero, zero], 1)
    v_r = prev_v_r = zero
    prev_v_b, prev_v_w = zero, zero
    vs, dense, sampled, defl = [], [], [], []
    for k in range(steps):
        x_r = heights[:, k]
        if k == 0:
            prev_v_b, prev_v_w, prev_v_r = s[:, 2], s[:, 3], v_r
        if kind in ("state", "state-preview"):
            parts = [s, x_r[:, None], v_r[:, None]]
        else:
            parts = [s[:, 2:4], v_r[:, None], prev_v_b[:, None], prev_v_w[:, None],
                     prev_v_r[:, None]]
        if n_ahead:
            parts.append(heights[:, k + 1:k + 1 + n_ahead] - x_r[:, None])
        if actor is None:
            c_a = k_a = zero
        else:
            obs = torch.cat(parts, 1)
            if float32_obs:
                obs = obs.float().double()
            c_a, k_a = setting(actor(obs), p)
        M, g, u, w, A2 = car.maps(p.k_b + k_a, p.c_b + c_a)
        vs.append(s[:, 2])
        defl.append(s[:, 0] - s[:, 1])
        sampled.append((A2 * s).sum(1))
        f_r = (p.k_w * x_r)[:, None]
        old = s
        gf = g * f_r
        inner = [s]
        for _ in range(car.n_int):
            s = (M * s[:, None, :]).sum(2) + gf
            inner.append(s)
        S = torch.stack(inner, 1)                                   # (n, n_int + 1, 4)
        dense.append((S[:, :-1] * u[:, None, :] + S[:, 1:] * w[:, None, :]).sum(2))
        prev_v_b, prev_v_w, prev_v_r = old[:, 2], old[:, 3], v_r
        v_r = (heights[:, k + 1] - x_r) / dt
    return Episode(torch.stack(vs, 1), torch.stack(dense, 1), torch.stack(sampled, 1),
                   torch.stack(defl, 1))
