"""The quarter car in torch, differentiable, matching `vehicle.quarter_car.step`.

Same equations, same integration: over a control step the setting (k_a, c_a)
is held, the road height is held over ``m`` equal sub-steps, and each
sub-step is split into ``n_int = ceil((dt/m) / MAX_INTERNAL_DT)`` classical
RK4 steps. Road velocity is zero (as `simulation.simulate` passes it), so
only k_w·x_r drives the wheel.

Two forms, equal to rounding:

- `step`: one control step in plain torch ops, the four RK4 stages spelled
  out as in the numba kernel; autograd differentiates it. The reference.
- `rollout`: T control steps at once through `QuarterCarRollout`, whose
  forward is the same RK4 in a numba kernel and whose backward is the
  hand-written reverse pass of those RK4 stages (the discrete adjoint: exact
  gradients of the discrete simulator, not of the ODE). Autograd through
  `step` builds ~100 tiny nodes per control step; at 50 roads × 1000 steps its
  backward pass takes seconds, the kernels a few milliseconds
  (benchmarks/oracle numbers in the module `optimize`).
"""

from __future__ import annotations

import math

import numba
import numpy as np
import torch

from ...vehicle.params import QuarterCarParams
from ...vehicle.quarter_car import MAX_INTERNAL_DT


def internal_steps(dt: float, substeps: int) -> int:
    """RK4 steps per road sub-step, as the numba kernel chooses them."""
    return max(1, math.ceil((dt / substeps) / MAX_INTERNAL_DT - 1e-9))


def _derivative(xb, xw, vb, vw, K, C, fr, p: QuarterCarParams):
    F = -K * (xb - xw) - C * (vb - vw)
    return vb, vw, F / p.m_b, (-F + fr - p.k_w * xw - p.c_w * vw) / p.m_w


def step(state: torch.Tensor, k_a: torch.Tensor, c_a: torch.Tensor, x_r: torch.Tensor,
         params: QuarterCarParams, dt: float) -> tuple[torch.Tensor, torch.Tensor]:
    """One control step, stage by stage (mirrors `vehicle.quarter_car.step`).

    Parameters
    ----------
    state : Tensor, shape (n, 4)
        ``[x_b, x_w, ẋ_b, ẋ_w]`` [m, m, m/s, m/s].
    k_a, c_a : Tensor, shape (n,)
        Actuator stiffness [N/m] and damping [N·s/m], held over the step.
    x_r : Tensor, shape (n, m)
        Road height [m], column j held over the j-th of m equal sub-steps.
    params : QuarterCarParams
    dt : float, [s]

    Returns
    -------
    next_state : Tensor, shape (n, 4)
    a_b : Tensor, shape (n,)
        ẍ_b [m/s²] at the start of the step with this step's setting.
    """
    p = params
    m = x_r.shape[1]
    n_int = internal_steps(dt, m)
    h = dt / m / n_int
    K = p.k_b + k_a
    C = p.c_b + c_a
    xb, xw, vb, vw = state.unbind(-1)
    a_b = (-K * (xb - xw) - C * (vb - vw)) / p.m_b
    for j in range(m):
        fr = p.k_w * x_r[:, j]
        for _ in range(n_int):
            k1 = _derivative(xb, xw, vb, vw, K, C, fr, p)
            s2 = [x + 0.5 * h * k for x, k in zip((xb, xw, vb, vw), k1, strict=True)]
            k2 = _derivative(*s2, K, C, fr, p)
            s3 = [x + 0.5 * h * k for x, k in zip((xb, xw, vb, vw), k2, strict=True)]
            k3 = _derivative(*s3, K, C, fr, p)
            s4 = [x + h * k for x, k in zip((xb, xw, vb, vw), k3, strict=True)]
            k4 = _derivative(*s4, K, C, fr, p)
            xb, xw, vb, vw = (x + h / 6.0 * (a + 2.0 * b + 2.0 * c + d) for x, a, b, c, d
                              in zip((xb, xw, vb, vw), k1, k2, k3, k4, strict=True))
    return torch.stack([xb, xw, vb, vw], dim=-1), a_b


@numba.njit(cache=True)
def _f(xb, xw, vb, vw, K, C, fr, m_b, m_w, k_w, c_w):
    F = -K * (xb - xw) - C * (vb - vw)
    return vb, vw, F / m_b, (-F + fr - k_w * xw - c_w * vw) / m_w


@numba.njit(cache=True)
def _rk4(xb, xw, vb, vw, K, C, fr, h, m_b, m_w, k_w, c_w):
    """One RK4 step in the numba kernel's arithmetic order."""
    k1xb, k1xw, k1vb, k1vw = _f(xb, xw, vb, vw, K, C, fr, m_b, m_w, k_w, c_w)
    xb2 = xb + 0.5 * h * k1xb
    xw2 = xw + 0.5 * h * k1xw
    vb2 = vb + 0.5 * h * k1vb
    vw2 = vw + 0.5 * h * k1vw
    k2xb, k2xw, k2vb, k2vw = _f(xb2, xw2, vb2, vw2, K, C, fr, m_b, m_w, k_w, c_w)
    xb3 = xb + 0.5 * h * k2xb
    xw3 = xw + 0.5 * h * k2xw
    vb3 = vb + 0.5 * h * k2vb
    vw3 = vw + 0.5 * h * k2vw
    k3xb, k3xw, k3vb, k3vw = _f(xb3, xw3, vb3, vw3, K, C, fr, m_b, m_w, k_w, c_w)
    xb4 = xb + h * k3xb
    xw4 = xw + h * k3xw
    vb4 = vb + h * k3vb
    vw4 = vw + h * k3vw
    _, _, k4vb, k4vw = _f(xb4, xw4, vb4, vw4, K, C, fr, m_b, m_w, k_w, c_w)
    s = h / 6.0
    return (xb + s * (k1xb + 2.0 * k2xb + 2.0 * k3xb + vb4),
            xw + s * (k1xw + 2.0 * k2xw + 2.0 * k3xw + vw4),
            vb + s * (k1vb + 2.0 * k2vb + 2.0 * k3vb + k4vb),
            vw + s * (k1vw + 2.0 * k2vw + 2.0 * k3vw + k4vw))


@numba.njit(cache=True)
def _forward(k_a, c_a, x_r, s0, m_b, m_w, k_b, c_b, k_w, c_w, dt, n_int, out, a_b):
    n, T, m = x_r.shape
    h = dt / m / n_int
    for i in range(n):
        xb, xw, vb, vw = s0[i, 0], s0[i, 1], s0[i, 2], s0[i, 3]
        out[i, 0, 0], out[i, 0, 1], out[i, 0, 2], out[i, 0, 3] = xb, xw, vb, vw
        for k in range(T):
            K = k_b + k_a[i, k]
            C = c_b + c_a[i, k]
            a_b[i, k] = (-K * (xb - xw) - C * (vb - vw)) / m_b
            for j in range(m):
                fr = k_w * x_r[i, k, j]
                for _ in range(n_int):
                    xb, xw, vb, vw = _rk4(xb, xw, vb, vw, K, C, fr, h, m_b, m_w, k_w, c_w)
            out[i, k + 1, 0], out[i, k + 1, 1], out[i, k + 1, 2], out[i, k + 1, 3] = (
                xb, xw, vb, vw)


@numba.njit(cache=True)
def _f_vjp(lam, s, K, C, m_b, m_w, k_w, c_w, g_s):
    """Add lamᵀ ∂f/∂s to g_s; return (lamᵀ ∂f/∂K, lamᵀ ∂f/∂C) at state s."""
    # f = [vb, vw, F/m_b, (−F + fr − k_w xw − c_w vw)/m_w], F = −K(xb − xw) − C(vb − vw).
    lF = lam[2] / m_b - lam[3] / m_w                       # ∂L/∂F
    g_s[0] += -K * lF
    g_s[1] += K * lF - k_w / m_w * lam[3]
    g_s[2] += lam[0] - C * lF
    g_s[3] += lam[1] + C * lF - c_w / m_w * lam[3]
    return -(s[0] - s[1]) * lF, -(s[2] - s[3]) * lF


RK4_C = (0.0, 0.5, 0.5, 1.0)
"""RK4 stage offsets: s_j = s + c_j·h·k_{j−1}."""
RK4_B = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)
"""RK4 weights: s' = s + h·Σ b_j k_j."""


@numba.njit(cache=True)
def _backward(k_a, c_a, x_r, states, grad_states, grad_a_b, m_b, m_w, k_b, c_b, k_w, c_w, dt,
              n_int, grad_k, grad_c, grad_s0):
    n, T, m = x_r.shape
    h = dt / m / n_int
    n_sub = m * n_int
    path = np.empty((n_sub + 1, 4))                        # internal states of one step
    frs = np.empty(n_sub)
    lam = np.empty(4)
    st = np.empty((4, 4))                                  # stage states s1..s4
    lk = np.empty((4, 4))                                  # adjoints of k1..k4
    ls = np.empty(4)
    g = np.empty(4)
    for i in range(n):
        for r in range(4):
            lam[r] = grad_states[i, T, r]
        for k in range(T - 1, -1, -1):
            K = k_b + k_a[i, k]
            C = c_b + c_a[i, k]
            xb, xw, vb, vw = states[i, k, 0], states[i, k, 1], states[i, k, 2], states[i, k, 3]
            path[0, 0], path[0, 1], path[0, 2], path[0, 3] = xb, xw, vb, vw
            q = 0
            for j in range(m):
                fr = k_w * x_r[i, k, j]
                for _ in range(n_int):
                    frs[q] = fr
                    xb, xw, vb, vw = _rk4(xb, xw, vb, vw, K, C, fr, h, m_b, m_w, k_w, c_w)
                    q += 1
                    path[q, 0], path[q, 1], path[q, 2], path[q, 3] = xb, xw, vb, vw
            gK = 0.0
            gC = 0.0
            for q in range(n_sub - 1, -1, -1):
                # Recompute the stages of internal step q: s_j = s + c_j·h·k_{j−1}.
                fr = frs[q]
                for r in range(4):
                    st[0, r] = path[q, r]
                for j in range(1, 4):
                    kj = _f(st[j - 1, 0], st[j - 1, 1], st[j - 1, 2], st[j - 1, 3], K, C, fr,
                            m_b, m_w, k_w, c_w)
                    for r in range(4):
                        st[j, r] = path[q, r] + RK4_C[j] * h * kj[r]
                # s' = s + h/6 (k1 + 2 k2 + 2 k3 + k4); lam = ∂L/∂s'.
                for r in range(4):
                    ls[r] = lam[r]
                    for j in range(4):
                        lk[j, r] = RK4_B[j] * h * lam[r]
                # k_j = f(s_j), back from k4 to k1; each s_j feeds s and k_{j−1}.
                for j in range(3, -1, -1):
                    g[:] = 0.0
                    a, b = _f_vjp(lk[j], st[j], K, C, m_b, m_w, k_w, c_w, g)
                    gK += a
                    gC += b
                    for r in range(4):
                        ls[r] += g[r]
                        if j > 0:
                            lk[j - 1, r] += RK4_C[j] * h * g[r]
                for r in range(4):
                    lam[r] = ls[r]
            # a_b[k] = (−K (xb − xw) − C (vb − vw)) / m_b at the step's start state.
            ga = grad_a_b[i, k] / m_b
            d = states[i, k, 0] - states[i, k, 1]
            d_dot = states[i, k, 2] - states[i, k, 3]
            grad_k[i, k] = gK - d * ga
            grad_c[i, k] = gC - d_dot * ga
            lam[0] += grad_states[i, k, 0] - K * ga
            lam[1] += grad_states[i, k, 1] + K * ga
            lam[2] += grad_states[i, k, 2] - C * ga
            lam[3] += grad_states[i, k, 3] + C * ga
        for r in range(4):
            grad_s0[i, r] = lam[r]


def _np(t: torch.Tensor) -> np.ndarray:
    return np.ascontiguousarray(t.detach().cpu().numpy(), dtype=np.float64)


class QuarterCarRollout(torch.autograd.Function):
    """T control steps: (k_a, c_a (n, T), x_r (n, T, m), s0 (n, 4)) → (states, a_b).

    states (n, T + 1, 4) at t_k, k = 0..T; a_b (n, T) ẍ_b at t_k with step k's
    setting. Differentiable in k_a, c_a and s0 (not x_r). Forward and backward
    run in numba on float64 CPU arrays.
    """

    @staticmethod
    def forward(ctx, k_a: torch.Tensor, c_a: torch.Tensor, x_r: torch.Tensor,
                s0: torch.Tensor, params: QuarterCarParams, dt: float
                ) -> tuple[torch.Tensor, torch.Tensor]:
        p = params
        n_int = internal_steps(dt, x_r.shape[-1])
        ka, ca, xr = _np(k_a), _np(c_a), _np(x_r)
        n, T = xr.shape[0], xr.shape[1]
        out, a_b = np.empty((n, T + 1, 4)), np.empty((n, T))
        _forward(ka, ca, xr, _np(s0), p.m_b, p.m_w, p.k_b, p.c_b, p.k_w, p.c_w, float(dt),
                 n_int, out, a_b)
        ctx.arrays = (ka, ca, xr, out)
        ctx.params, ctx.dt, ctx.n_int = p, float(dt), n_int
        ctx.like = k_a
        as_t = lambda a: torch.from_numpy(a).to(dtype=k_a.dtype, device=k_a.device)  # noqa: E731
        return as_t(out), as_t(a_b)

    @staticmethod
    def backward(ctx, grad_states: torch.Tensor | None, grad_a_b: torch.Tensor | None):
        ka, ca, xr, states = ctx.arrays
        p = ctx.params
        n, T = ka.shape
        gS = np.zeros(states.shape) if grad_states is None else _np(grad_states)
        gA = np.zeros((n, T)) if grad_a_b is None else _np(grad_a_b)
        gk, gc, g0 = np.empty((n, T)), np.empty((n, T)), np.empty((n, 4))
        _backward(ka, ca, xr, states, gS, gA, p.m_b, p.m_w, p.k_b, p.c_b, p.k_w, p.c_w,
                  ctx.dt, ctx.n_int, gk, gc, g0)
        like = ctx.like
        as_t = lambda a: torch.from_numpy(a).to(dtype=like.dtype, device=like.device)  # noqa: E731
        return as_t(gk), as_t(gc), None, as_t(g0), None, None


def rollout(state0: torch.Tensor, k_a: torch.Tensor, c_a: torch.Tensor, x_r: torch.Tensor,
            params: QuarterCarParams, dt: float) -> tuple[torch.Tensor, torch.Tensor]:
    """States and body accelerations over T control steps (differentiable).

    Parameters
    ----------
    state0 : Tensor, shape (n, 4)
        ``[x_b, x_w, ẋ_b, ẋ_w]`` at t = 0.
    k_a, c_a : Tensor, shape (n, T), [N/m], [N·s/m]
    x_r : Tensor, shape (n, T, m), [m]
        Road heights: control step k holds x_r[:, k, j] over its j-th sub-step.
    params : QuarterCarParams
    dt : float, [s]

    Returns
    -------
    states : Tensor, shape (n, T + 1, 4)
        States at t_k = k·dt, k = 0..T.
    a_b : Tensor, shape (n, T)
        ẍ_b at t_k with step k's setting [m/s²] (as `SimulationRecord.a_b`).
    """
    return QuarterCarRollout.apply(k_a, c_a, x_r, state0, params, float(dt))
