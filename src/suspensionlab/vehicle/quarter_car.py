"""Quarter-car dynamics: a pure, batched step.

Equations of motion (state ``[x_b, x_w, ẋ_b, ẋ_w]``, all absolute, SI)::

    F   = -(k_b + k_a)(x_b - x_w) - (c_b + c_a)(ẋ_b - ẋ_w)    suspension force on the body
    m_b ẍ_b = F
    m_w ẍ_w = -F + k_w (x_r - x_w) + c_w (ẋ_r - ẋ_w)

The seed's Eq. (4) writes the actuator force as f_a = (k_b + k_a)·x_b +
(c_b + c_a)·ẋ_b, i.e. acting on the body's absolute position and velocity.
A spring and a damper mounted between body and wheel can only act on the
suspension deflection x_b − x_w and its rate, which is also what the authors'
code integrates; we follow physics (PAPER_NOTES.md).

Integration: over one control step the actuator setting (k_a, c_a) is held, and
the road input is held piecewise constant over ``m`` equal road sub-steps
(``m = 1`` is the seed's set-up: one road sample per 0.01 s step). Each road
sub-step is integrated with classical RK4 on an internal step of at most
`MAX_INTERNAL_DT`; against ``solve_ivp`` at rtol 1e-10 it is accurate to
about 1e-8 m in x_b and 2e-5 m/s² in ẍ_b over 10 s of the seed's roughest road
(tests/test_vehicle_quarter_car.py).

The kernels are compiled with numba: a 4-state RK4 per env is a few hundred
flops, far below numpy's per-call overhead at the batch sizes RL uses.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .params import QuarterCarParams

MAX_INTERNAL_DT = 2.0e-3
"""Largest internal RK4 step [s]: wheel-hop ω·h ≈ 0.12 keeps RK4's error ≪ 1e-6 m."""

PARALLEL_MIN_ENVS = 512
"""Batches at least this large run the threaded kernel; smaller ones the serial one."""


def _make_kernel(parallel: bool):
    rng = numba.prange if parallel else range

    @numba.njit(parallel=parallel, cache=True, fastmath=False)
    def kernel(state, k_a, c_a, x_r, v_r, m_b, m_w, k_b, c_b, k_w, c_w, dt, out, a_b0):
        n = state.shape[0]
        m = x_r.shape[1]
        h_road = dt / m
        n_int = max(1, math.ceil(h_road / MAX_INTERNAL_DT - 1e-9))
        h = h_road / n_int
        for i in rng(n):
            K = k_b + k_a[i]
            C = c_b + c_a[i]
            xb = state[i, 0]
            xw = state[i, 1]
            vb = state[i, 2]
            vw = state[i, 3]
            a_b0[i] = (-K * (xb - xw) - C * (vb - vw)) / m_b
            for j in range(m):
                # Road force terms held over the sub-step.
                fr = k_w * x_r[i, j] + c_w * v_r[i, j]
                for _ in range(n_int):
                    # RK4 stage 1
                    F = -K * (xb - xw) - C * (vb - vw)
                    k1xb = vb
                    k1xw = vw
                    k1vb = F / m_b
                    k1vw = (-F + fr - k_w * xw - c_w * vw) / m_w
                    # stage 2
                    xb2 = xb + 0.5 * h * k1xb
                    xw2 = xw + 0.5 * h * k1xw
                    vb2 = vb + 0.5 * h * k1vb
                    vw2 = vw + 0.5 * h * k1vw
                    F = -K * (xb2 - xw2) - C * (vb2 - vw2)
                    k2xb = vb2
                    k2xw = vw2
                    k2vb = F / m_b
                    k2vw = (-F + fr - k_w * xw2 - c_w * vw2) / m_w
                    # stage 3
                    xb3 = xb + 0.5 * h * k2xb
                    xw3 = xw + 0.5 * h * k2xw
                    vb3 = vb + 0.5 * h * k2vb
                    vw3 = vw + 0.5 * h * k2vw
                    F = -K * (xb3 - xw3) - C * (vb3 - vw3)
                    k3xb = vb3
                    k3xw = vw3
                    k3vb = F / m_b
                    k3vw = (-F + fr - k_w * xw3 - c_w * vw3) / m_w
                    # stage 4
                    xb4 = xb + h * k3xb
                    xw4 = xw + h * k3xw
                    vb4 = vb + h * k3vb
                    vw4 = vw + h * k3vw
                    F = -K * (xb4 - xw4) - C * (vb4 - vw4)
                    k4vb = F / m_b
                    k4vw = (-F + fr - k_w * xw4 - c_w * vw4) / m_w
                    s = h / 6.0
                    xb = xb + s * (k1xb + 2.0 * k2xb + 2.0 * k3xb + vb4)
                    xw = xw + s * (k1xw + 2.0 * k2xw + 2.0 * k3xw + vw4)
                    vb = vb + s * (k1vb + 2.0 * k2vb + 2.0 * k3vb + k4vb)
                    vw = vw + s * (k1vw + 2.0 * k2vw + 2.0 * k3vw + k4vw)
            out[i, 0] = xb
            out[i, 1] = xw
            out[i, 2] = vb
            out[i, 3] = vw

    return kernel


_serial_kernel = _make_kernel(False)
_parallel_kernel = _make_kernel(True)


def _as_road(x: np.ndarray | float, n: int, name: str) -> np.ndarray:
    """Road input as a C-contiguous float64 array of shape (n, m)."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0:
        a = np.full((n, 1), float(a))
    elif a.ndim == 1:
        a = a.reshape(n, 1) if a.shape[0] == n else np.broadcast_to(a, (n, a.shape[0]))
    if a.shape[0] != n or a.ndim != 2 or a.shape[1] < 1:
        raise ValueError(f"{name} has shape {np.shape(x)}: must be (n,) or (n, m) with n = {n}")
    return np.ascontiguousarray(a)


def step(state: np.ndarray, k_a: np.ndarray, c_a: np.ndarray, x_r: np.ndarray,
         params: QuarterCarParams, dt: float, v_r: np.ndarray | None = None
         ) -> tuple[np.ndarray, np.ndarray]:
    """Advance a batch of quarter cars by one control step.

    Parameters
    ----------
    state : ndarray, shape (n, 4)
        ``[x_b, x_w, ẋ_b, ẋ_w]`` [m, m, m/s, m/s].
    k_a, c_a : ndarray, shape (n,) or scalar
        Actuator stiffness [N/m] and damping [N·s/m], held over the step. Not
        clipped here: the caller maps actions into the bounds.
    x_r : ndarray, shape (n,) or (n, m)
        Road height [m]; with ``m`` columns, column j is held over
        ``[j·dt/m, (j+1)·dt/m)``.
    params : QuarterCarParams
    dt : float
        Control step [s].
    v_r : ndarray, same shape as x_r, optional
        Road velocity [m/s], only felt through c_w; zero if omitted.

    Returns
    -------
    next_state : ndarray, shape (n, 4)
    a_b : ndarray, shape (n,)
        Body acceleration ẍ_b [m/s²] at the start of the step, with this step's
        (k_a, c_a) applied.
    """
    state = np.ascontiguousarray(state, dtype=np.float64)
    if state.ndim != 2 or state.shape[1] != 4:
        raise ValueError(f"state has shape {state.shape}: must be (n, 4)")
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt = {dt!r}: must be a finite number > 0")
    n = state.shape[0]
    k_a = np.ascontiguousarray(np.broadcast_to(np.asarray(k_a, dtype=np.float64), (n,)))
    c_a = np.ascontiguousarray(np.broadcast_to(np.asarray(c_a, dtype=np.float64), (n,)))
    x_r = _as_road(x_r, n, "x_r")
    v_r = np.zeros_like(x_r) if v_r is None else _as_road(v_r, n, "v_r")
    if v_r.shape != x_r.shape:
        raise ValueError(f"v_r has shape {v_r.shape}: must match x_r {x_r.shape}")
    out = np.empty_like(state)
    a_b = np.empty(n)
    kernel = _parallel_kernel if n >= PARALLEL_MIN_ENVS else _serial_kernel
    p = params
    kernel(state, k_a, c_a, x_r, v_r, p.m_b, p.m_w, p.k_b, p.c_b, p.k_w, p.c_w,
           float(dt), out, a_b)
    return out, a_b


def derivatives(state: np.ndarray, k_a: np.ndarray | float, c_a: np.ndarray | float,
                x_r: np.ndarray | float, params: QuarterCarParams,
                v_r: np.ndarray | float = 0.0) -> np.ndarray:
    """Time derivative of the state, shape (n, 4); the reference for tests and solve_ivp."""
    s = np.atleast_2d(np.asarray(state, dtype=np.float64))
    x_w, v_b, v_w = s[:, 1], s[:, 2], s[:, 3]
    F = suspension_force(s, k_a, c_a, params)
    a_w = (-F + params.k_w * (x_r - x_w) + params.c_w * (v_r - v_w)) / params.m_w
    return np.stack([v_b, v_w, F / params.m_b, a_w], axis=-1)


def suspension_force(state: np.ndarray, k_a: np.ndarray | float, c_a: np.ndarray | float,
                     params: QuarterCarParams) -> np.ndarray:
    """Suspension force on the body F = −(k_b + k_a)(x_b − x_w) − (c_b + c_a)(ẋ_b − ẋ_w) [N]."""
    s = np.atleast_2d(state)
    return (-(params.k_b + k_a) * (s[:, 0] - s[:, 1])
            - (params.c_b + c_a) * (s[:, 2] - s[:, 3]))


def actuator_force(state: np.ndarray, k_a: np.ndarray | float, c_a: np.ndarray | float
                   ) -> np.ndarray:
    """The controlled part of the suspension force, −k_a(x_b − x_w) − c_a(ẋ_b − ẋ_w) [N]."""
    s = np.atleast_2d(state)
    return -k_a * (s[:, 0] - s[:, 1]) - c_a * (s[:, 2] - s[:, 3])


def tyre_force(state: np.ndarray, x_r: np.ndarray | float, params: QuarterCarParams,
               v_r: np.ndarray | float = 0.0) -> np.ndarray:
    """Dynamic tyre force k_w(x_r − x_w) + c_w(ẋ_r − ẋ_w) [N] (positive pushes the wheel up)."""
    s = np.atleast_2d(state)
    return params.k_w * (x_r - s[:, 1]) + params.c_w * (v_r - s[:, 3])
