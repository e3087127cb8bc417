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
- `rollout`: T control steps at once through `QuarterCarRollout`, whose forward and
  backward are `linear.forward` and `linear.backward` on the quarter car's linear model,
  read off `derivative` (`quarter_plant`): RK4 of the affine equations is one matrix per
  internal step, and the backward pass is its exact discrete adjoint (exact gradients of the
  discrete simulator, not of the ODE). `forward_np` / `backward_np` are the same without
  torch. Autograd through `step` builds ~100 tiny nodes per control step; at 50 roads ×
  1000 steps its backward pass takes seconds, the kernels a few milliseconds.
"""

from __future__ import annotations

import functools

import numpy as np
import torch

from ...common.validation import InputError
from ...vehicle.params import QuarterCarParams
from ...vehicle.quarter_car import derivative, internal_steps, rk4
from . import linear


def require_linear(params: QuarterCarParams) -> None:
    """`InputError` unless the plant is linear: the oracle's adjoint uses that the
    derivative is affine in the state (the nonlinear terms of ``params.nonlinear`` are not)."""
    if params.nonlinear.active:
        raise InputError(f"nonlinear = {params.nonlinear}: the oracle needs the linear plant "
                         "(every nonlinear term off: vehicle.nonlinear.OFF)")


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
        ex, n_int = _expansion(params, float(dt), f_r.shape[-1])
        tr = linear.forward(ex, _np(k_a)[..., None], _np(c_a)[..., None], _np(f_r)[..., None],
                            _np(s0), n_int, dense=False)
        ctx.tr, ctx.like = tr, k_a
        as_t = lambda a: torch.from_numpy(np.ascontiguousarray(a)).to(  # noqa: E731
            dtype=k_a.dtype, device=k_a.device)
        return as_t(tr.states), as_t(tr.sampled)

    @staticmethod
    def backward(ctx, grad_states: torch.Tensor | None, grad_a_b: torch.Tensor | None):
        gk, gc, g0 = linear.backward(ctx.tr, None if grad_states is None else _np(grad_states),
                                     None if grad_a_b is None else _np(grad_a_b), None,
                                     with_s0=True)
        like = ctx.like
        as_t = lambda a: torch.from_numpy(a).to(dtype=like.dtype, device=like.device)  # noqa: E731
        return as_t(gk[..., 0]), as_t(gc[..., 0]), None, as_t(g0), None, None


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
    (`road_force`); s0 (n, 4). The same kernel as `QuarterCarRollout` (`linear.forward`).
    """
    f_r = np.asarray(f_r, dtype=np.float64)
    ex, n_int = _expansion(params, float(dt), f_r.shape[-1])
    tr = linear.forward(ex, np.asarray(k_a)[..., None], np.asarray(c_a)[..., None],
                        f_r[..., None], s0, n_int, dense=dense)
    return np.ascontiguousarray(tr.states), tr.sampled, tr.dense


def backward_np(k_a: np.ndarray, c_a: np.ndarray, f_r: np.ndarray, states: np.ndarray,
                grad_states: np.ndarray, grad_a_b: np.ndarray, grad_dense: np.ndarray,
                params: QuarterCarParams, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The exact discrete adjoint of `forward_np`: (∂L/∂k_a, ∂L/∂c_a), each (n, T), from
    ∂L/∂states, ∂L/∂(sampled ẍ_b) and ∂L/∂(true-time ẍ_b) (or 0 columns). Re-runs the
    forward pass (`linear.forward`) from states[:, 0]."""
    f_r = np.asarray(f_r, dtype=np.float64)
    ex, n_int = _expansion(params, float(dt), f_r.shape[-1])
    tr = linear.forward(ex, np.asarray(k_a)[..., None], np.asarray(c_a)[..., None],
                        f_r[..., None], np.asarray(states)[:, 0], n_int, dense=False)
    gd = np.asarray(grad_dense)
    gk, gc = linear.backward(tr, grad_states, grad_a_b, gd if gd.shape[-1] else None)
    return gk[..., 0], gc[..., 0]


@functools.lru_cache(maxsize=32)
def _expansion(params: QuarterCarParams, dt: float, substeps: int
               ) -> tuple[linear.Expansion, int]:
    """The quarter car's `linear.Expansion` for dt and m sub-steps, and n_int."""
    n_int = internal_steps(dt, substeps)
    return linear.expand(quarter_plant(params), dt / substeps / n_int), n_int


def quarter_plant(params: QuarterCarParams):
    """The quarter car as a `linear.LinearPlant` (`linear.plant_of`: read off
    `vehicle.quarter_car.derivative`; state ``[x_b, x_w, ẋ_b, ẋ_w]``; outputs ẋ_b and ẍ_b).
    InputError if nonlinear terms are on (`require_linear`)."""
    require_linear(params)
    return linear.plant_of(params)
