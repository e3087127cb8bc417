"""The quarter car in torch, differentiable, matching `vehicle.quarter_car.step`.

Same equations, same integration, built from the same function
(`vehicle.quarter_car.derivative` and its RK4 `make_rk4`): over a control
step the setting (k_a, c_a) is held, the road height and velocity are held
over ``m`` equal sub-steps (the road force k_w·x_r + c_w·ẋ_r), and each
sub-step is split into ``n_int = ceil((dt/m) / MAX_INTERNAL_DT)`` classical
RK4 steps.

Two forms, equal to rounding:

- `step`: one control step in plain torch ops, the four RK4 stages spelled
  out as in the numba kernel; autograd differentiates it. The reference.
- `rollout`: T control steps at once through `QuarterCarRollout`, whose
  forward is the same RK4 in a numba kernel and whose backward is the
  reverse pass of those RK4 stages (the discrete adjoint: exact gradients of
  the discrete simulator, not of the ODE). The derivative's Jacobians come
  from the derivative itself: it is affine in the state (for a fixed
  setting) and in K and C, so ∂f/∂s is read off f at unit states once per
  control step and ∂f/∂K, ∂f/∂C off f with only that force term on. Autograd through
  `step` builds ~100 tiny nodes per control step; at 50 roads × 1000 steps its
  backward pass takes seconds, the kernels a few milliseconds
  (benchmarks/oracle numbers in the module `optimize`).
"""

from __future__ import annotations

import math

import numba
import numpy as np
import torch

from ...common.validation import InputError
from ...vehicle.params import QuarterCarParams
from ...vehicle.quarter_car import (
    MAX_INTERNAL_DT,
    derivative,
    derivative_nb,
    midpoint_a_b,
    rk4,
    rk4_nb,
)


def require_linear(params: QuarterCarParams) -> None:
    """`InputError` unless the plant is linear: the oracle's adjoint uses that the
    derivative is affine in the state (the nonlinear terms of ``params.nonlinear`` are not)."""
    if params.nonlinear.active:
        raise InputError(f"nonlinear = {params.nonlinear}: the oracle needs the linear plant "
                         "(every nonlinear term off: vehicle.nonlinear.OFF)")


def internal_steps(dt: float, substeps: int) -> int:
    """RK4 steps per road sub-step, as the numba kernel chooses them."""
    return max(1, math.ceil((dt / substeps) / MAX_INTERNAL_DT - 1e-9))


def road_force(x_r, v_r, params: QuarterCarParams):
    """The road's force term on the wheel k_w·x_r + c_w·ẋ_r [N] (v_r None: zero)."""
    return params.k_w * x_r if v_r is None else params.k_w * x_r + params.c_w * v_r


def step(state: torch.Tensor, k_a: torch.Tensor, c_a: torch.Tensor, x_r: torch.Tensor,
         params: QuarterCarParams, dt: float, v_r: torch.Tensor | None = None
         ) -> tuple[torch.Tensor, torch.Tensor]:
    """One control step in torch ops (mirrors `vehicle.quarter_car.step`).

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
    v_r : Tensor, shape (n, m), optional
        Road velocity [m/s] over the same sub-steps (felt through c_w); zero if None.

    Returns
    -------
    next_state : Tensor, shape (n, 4)
    a_b : Tensor, shape (n,)
        ẍ_b [m/s²] at the start of the step with this step's setting.
    """
    p = params
    require_linear(p)
    m = x_r.shape[1]
    n_int = internal_steps(dt, m)
    h = dt / m / n_int
    K = p.k_b + k_a
    C = p.c_b + c_a
    f_r = road_force(x_r, v_r, p)
    xb, xw, vb, vw = state.unbind(-1)
    a_b = derivative(xb, xw, vb, vw, K, C, 0.0, p.m_b, p.m_w, p.k_w, p.c_w)[2]
    for j in range(m):
        for _ in range(n_int):
            xb, xw, vb, vw = rk4(xb, xw, vb, vw, h, K, C, f_r[:, j], p.m_b, p.m_w, p.k_w,
                                 p.c_w)
    return torch.stack([xb, xw, vb, vw], dim=-1), a_b


@numba.njit(cache=True)
def _forward(k_a, c_a, f_r, s0, m_b, m_w, k_b, c_b, k_w, c_w, dt, n_int, out, a_b, dense):
    """States, the seed's ẍ_b samples and, if dense has m·n_int columns (n, T, m·n_int),
    the true-time ẍ_b mid each internal RK4 step (`quarter_car.midpoint_a_b`)."""
    n, T, m = f_r.shape
    h = dt / m / n_int
    want = dense.shape[2] > 0
    for i in range(n):
        xb, xw, vb, vw = s0[i, 0], s0[i, 1], s0[i, 2], s0[i, 3]
        out[i, 0, 0], out[i, 0, 1], out[i, 0, 2], out[i, 0, 3] = xb, xw, vb, vw
        for k in range(T):
            K = k_b + k_a[i, k]
            C = c_b + c_a[i, k]
            a_b[i, k] = derivative_nb(xb, xw, vb, vw, K, C, 0.0, m_b, m_w, k_w, c_w)[2]
            q = 0
            for j in range(m):
                fr = f_r[i, k, j]
                for _ in range(n_int):
                    xb1, xw1, vb1, vw1 = rk4_nb(xb, xw, vb, vw, h, K, C, fr, m_b, m_w, k_w, c_w)
                    if want:
                        dense[i, k, q] = midpoint_a_b(xb, xw, vb, vw, xb1, xw1, vb1, vw1, h, K,
                                                      C, fr, m_b, m_w, k_w, c_w)
                        q += 1
                    xb, xw, vb, vw = xb1, xw1, vb1, vw1
            out[i, k + 1, 0], out[i, k + 1, 1], out[i, k + 1, 2], out[i, k + 1, 3] = (
                xb, xw, vb, vw)


@numba.njit(cache=True)
def _state_jacobian(K, C, m_b, m_w, k_w, c_w, J):
    """J[r, c] = ∂f_r/∂s_c of `derivative` (affine in s for a fixed K, C): f(e_c) − f(0)."""
    f0 = derivative_nb(0.0, 0.0, 0.0, 0.0, K, C, 0.0, m_b, m_w, k_w, c_w)
    for c in range(4):
        e = [0.0, 0.0, 0.0, 0.0]
        e[c] = 1.0
        f1 = derivative_nb(e[0], e[1], e[2], e[3], K, C, 0.0, m_b, m_w, k_w, c_w)
        for r in range(4):
            J[r, c] = f1[r] - f0[r]


@numba.njit(cache=True)
def _setting_jacobians(s, m_b, m_w, dK, dC):
    """∂f/∂K and ∂f/∂C at state s: f with only that force term on, minus f with none.

    f is linear in K and C, and the other terms (velocities, tyre) do not depend
    on them, so they are switched off (k_w = c_w = 0) to keep the difference exact.
    """
    f0 = derivative_nb(s[0], s[1], s[2], s[3], 0.0, 0.0, 0.0, m_b, m_w, 0.0, 0.0)
    fk = derivative_nb(s[0], s[1], s[2], s[3], 1.0, 0.0, 0.0, m_b, m_w, 0.0, 0.0)
    fc = derivative_nb(s[0], s[1], s[2], s[3], 0.0, 1.0, 0.0, m_b, m_w, 0.0, 0.0)
    for r in range(4):
        dK[r] = fk[r] - f0[r]
        dC[r] = fc[r] - f0[r]


RK4_C = (0.0, 0.5, 0.5, 1.0)
"""RK4 stage offsets: s_j = s + c_j·h·k_{j−1}."""
RK4_B = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)
"""RK4 weights: s' = s + h·Σ b_j k_j."""


@numba.njit(cache=True)
def _backward(k_a, c_a, f_r, states, grad_states, grad_a_b, m_b, m_w, k_b, c_b, k_w, c_w, dt,
              n_int, grad_k, grad_c, grad_s0, grad_dense):
    """The reverse pass; grad_dense (n, T, m·n_int) is ∂L/∂ of the true-time ẍ_b samples,
    or has 0 columns. A sample is a_mid = J₂·(½(s + s1) + h/8·J·(s − s1)) (the Hermite
    midpoint: f(s) − f(s1) = J·(s − s1) within one internal step), so its Jacobians are
    J₂·(½I ± h/8·J) for s and s1, and, J being affine in K and C, JK₂·mid + h/8·J₂·JK·(s − s1)
    for K (likewise C)."""
    n, T, m = f_r.shape
    h = dt / m / n_int
    n_sub = m * n_int
    want = grad_dense.shape[2] > 0
    h8 = 0.125 * h
    J0 = np.empty((4, 4))
    JK = np.empty((4, 4))
    JC = np.empty((4, 4))
    _state_jacobian(0.0, 0.0, m_b, m_w, k_w, c_w, J0)
    _state_jacobian(1.0, 0.0, m_b, m_w, k_w, c_w, JK)
    _state_jacobian(0.0, 1.0, m_b, m_w, k_w, c_w, JC)
    for r in range(4):
        for c in range(4):
            JK[r, c] -= J0[r, c]
            JC[r, c] -= J0[r, c]
    A0 = np.empty(4)
    A1 = np.empty(4)
    dlt = np.empty(4)
    mid = np.empty(4)
    path = np.empty((n_sub + 1, 4))                        # internal states of one step
    frs = np.empty(n_sub)
    lam = np.empty(4)
    st = np.empty((4, 4))                                  # stage states s1..s4
    lk = np.empty((4, 4))                                  # adjoints of k1..k4
    ls = np.empty(4)
    J = np.empty((4, 4))
    dK = np.empty(4)
    dC = np.empty(4)
    for i in range(n):
        for r in range(4):
            lam[r] = grad_states[i, T, r]
        for k in range(T - 1, -1, -1):
            K = k_b + k_a[i, k]
            C = c_b + c_a[i, k]
            _state_jacobian(K, C, m_b, m_w, k_w, c_w, J)
            if want:                                       # ∂a_mid/∂s and ∂a_mid/∂s1
                for c in range(4):
                    JJ = 0.0
                    for r in range(4):
                        JJ += J[2, r] * J[r, c]
                    A0[c] = 0.5 * J[2, c] + h8 * JJ
                    A1[c] = 0.5 * J[2, c] - h8 * JJ
            xb, xw, vb, vw = states[i, k, 0], states[i, k, 1], states[i, k, 2], states[i, k, 3]
            path[0, 0], path[0, 1], path[0, 2], path[0, 3] = xb, xw, vb, vw
            q = 0
            for j in range(m):
                fr = f_r[i, k, j]
                for _ in range(n_int):
                    frs[q] = fr
                    xb, xw, vb, vw = rk4_nb(xb, xw, vb, vw, h, K, C, fr, m_b, m_w, k_w, c_w)
                    q += 1
                    path[q, 0], path[q, 1], path[q, 2], path[q, 3] = xb, xw, vb, vw
            gK = 0.0
            gC = 0.0
            for q in range(n_sub - 1, -1, -1):
                gd = grad_dense[i, k, q] if want else 0.0
                if gd != 0.0:
                    for r in range(4):
                        dlt[r] = path[q, r] - path[q + 1, r]
                    for r in range(4):
                        acc = 0.0
                        for c in range(4):
                            acc += J[r, c] * dlt[c]
                        mid[r] = 0.5 * (path[q, r] + path[q + 1, r]) + h8 * acc
                    aK = 0.0
                    aC = 0.0
                    for r in range(4):
                        accK = 0.0
                        accC = 0.0
                        for c in range(4):
                            accK += JK[r, c] * dlt[c]
                            accC += JC[r, c] * dlt[c]
                        aK += JK[2, r] * mid[r] + h8 * J[2, r] * accK
                        aC += JC[2, r] * mid[r] + h8 * J[2, r] * accC
                    gK += gd * aK
                    gC += gd * aC
                    for r in range(4):
                        lam[r] += gd * A1[r]
                # Recompute the stages of internal step q: s_j = s + c_j·h·k_{j−1}.
                fr = frs[q]
                for r in range(4):
                    st[0, r] = path[q, r]
                for j in range(1, 4):
                    kj = derivative_nb(st[j - 1, 0], st[j - 1, 1], st[j - 1, 2], st[j - 1, 3],
                                       K, C, fr, m_b, m_w, k_w, c_w)
                    for r in range(4):
                        st[j, r] = path[q, r] + RK4_C[j] * h * kj[r]
                # s' = s + h Σ b_j k_j; lam = ∂L/∂s'.
                for r in range(4):
                    ls[r] = lam[r]
                    for j in range(4):
                        lk[j, r] = RK4_B[j] * h * lam[r]
                # k_j = f(s_j), back from k4 to k1; each s_j feeds s and k_{j−1}.
                for j in range(3, -1, -1):
                    _setting_jacobians(st[j], m_b, m_w, dK, dC)
                    for r in range(4):
                        gK += lk[j, r] * dK[r]
                        gC += lk[j, r] * dC[r]
                    for c in range(4):
                        g = 0.0
                        for r in range(4):
                            g += lk[j, r] * J[r, c]
                        ls[c] += g
                        if j > 0:
                            lk[j - 1, c] += RK4_C[j] * h * g
                for r in range(4):
                    lam[r] = ls[r] + gd * A0[r]
            # a_b[k] = f(s_k)[2] at the step's start state (no road term).
            ga = grad_a_b[i, k]
            _setting_jacobians(states[i, k], m_b, m_w, dK, dC)
            grad_k[i, k] = gK + dK[2] * ga
            grad_c[i, k] = gC + dC[2] * ga
            for c in range(4):
                lam[c] += grad_states[i, k, c] + J[2, c] * ga
        for r in range(4):
            grad_s0[i, r] = lam[r]


def _np(t: torch.Tensor) -> np.ndarray:
    return np.ascontiguousarray(t.detach().cpu().numpy(), dtype=np.float64)


class QuarterCarRollout(torch.autograd.Function):
    """T control steps: (k_a, c_a (n, T), f_r (n, T, m), s0 (n, 4)) → (states, a_b).

    f_r is the road force k_w·x_r + c_w·ẋ_r of each sub-step (`road_force`).
    states (n, T + 1, 4) at t_k, k = 0..T; a_b (n, T) ẍ_b at t_k with step k's
    setting. Differentiable in k_a, c_a and s0 (not the road). Forward and
    backward run in numba on float64 CPU arrays.
    """

    @staticmethod
    def forward(ctx, k_a: torch.Tensor, c_a: torch.Tensor, f_r: torch.Tensor,
                s0: torch.Tensor, params: QuarterCarParams, dt: float
                ) -> tuple[torch.Tensor, torch.Tensor]:
        p = params
        require_linear(p)
        n_int = internal_steps(dt, f_r.shape[-1])
        ka, ca, xr = _np(k_a), _np(c_a), _np(f_r)
        n, T = xr.shape[0], xr.shape[1]
        out, a_b = np.empty((n, T + 1, 4)), np.empty((n, T))
        _forward(ka, ca, xr, _np(s0), p.m_b, p.m_w, p.k_b, p.c_b, p.k_w, p.c_w, float(dt),
                 n_int, out, a_b, np.empty((n, T, 0)))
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
                  ctx.dt, ctx.n_int, gk, gc, g0, np.empty((n, T, 0)))
        like = ctx.like
        as_t = lambda a: torch.from_numpy(a).to(dtype=like.dtype, device=like.device)  # noqa: E731
        return as_t(gk), as_t(gc), None, as_t(g0), None, None


def rollout(state0: torch.Tensor, k_a: torch.Tensor, c_a: torch.Tensor, x_r: torch.Tensor,
            params: QuarterCarParams, dt: float, v_r: torch.Tensor | None = None
            ) -> tuple[torch.Tensor, torch.Tensor]:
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
    v_r : Tensor, shape (n, T, m), optional
        Road velocity over the same sub-steps [m/s] (felt through c_w); zero if None.

    Returns
    -------
    states : Tensor, shape (n, T + 1, 4)
        States at t_k = k·dt, k = 0..T.
    a_b : Tensor, shape (n, T)
        ẍ_b at t_k with step k's setting [m/s²] (as `SimulationRecord.a_b`).
    """
    return QuarterCarRollout.apply(k_a, c_a, road_force(x_r, v_r, params), state0, params,
                                   float(dt))


def forward_np(k_a: np.ndarray, c_a: np.ndarray, f_r: np.ndarray, s0: np.ndarray,
               params: QuarterCarParams, dt: float, dense: bool = True
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """T control steps in numpy (no torch): states (n, T + 1, 4), the seed's ẍ_b samples
    (n, T) and the true-time ẍ_b (n, T, q) (q = 0 columns if not `dense`).

    k_a, c_a (n, T) [N/m, N·s/m]; f_r (n, T, m) the road force of each sub-step
    (`road_force`); s0 (n, 4). The same kernel as `QuarterCarRollout`.
    """
    p = params
    require_linear(p)
    k_a, c_a, f_r, s0 = (np.ascontiguousarray(a, dtype=np.float64) for a in (k_a, c_a, f_r, s0))
    n, T, m = f_r.shape
    n_int = internal_steps(dt, m)
    out, a_b = np.empty((n, T + 1, 4)), np.empty((n, T))
    a_d = np.empty((n, T, m * n_int if dense else 0))
    _forward(k_a, c_a, f_r, s0, p.m_b, p.m_w, p.k_b, p.c_b, p.k_w, p.c_w, float(dt), n_int,
             out, a_b, a_d)
    return out, a_b, a_d


def backward_np(k_a: np.ndarray, c_a: np.ndarray, f_r: np.ndarray, states: np.ndarray,
                grad_states: np.ndarray, grad_a_b: np.ndarray, grad_dense: np.ndarray,
                params: QuarterCarParams, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The exact discrete adjoint of `forward_np`: (∂L/∂k_a, ∂L/∂c_a), each (n, T), from
    ∂L/∂states, ∂L/∂(sampled ẍ_b) and ∂L/∂(true-time ẍ_b) (or 0 columns)."""
    p = params
    require_linear(p)
    n, T, m = f_r.shape
    n_int = internal_steps(dt, m)
    gk, gc, g0 = np.empty((n, T)), np.empty((n, T)), np.empty((n, 4))
    _backward(np.ascontiguousarray(k_a, dtype=np.float64),
              np.ascontiguousarray(c_a, dtype=np.float64),
              np.ascontiguousarray(f_r, dtype=np.float64), states,
              np.ascontiguousarray(grad_states), np.ascontiguousarray(grad_a_b), p.m_b, p.m_w,
              p.k_b, p.c_b, p.k_w, p.c_w, float(dt), n_int, gk, gc, g0,
              np.ascontiguousarray(grad_dense))
    return gk, gc
