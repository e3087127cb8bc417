"""Quarter-car dynamics: a pure, batched step.

Equations of motion (state ``[x_b, x_w, ẋ_b, ẋ_w]``, all absolute, SI)::

    F   = -(k_b + k_a)(x_b - x_w) - (c_b + c_a)(ẋ_b - ẋ_w)    suspension force on the body
    m_b ẍ_b = F
    m_w ẍ_w = -F + k_w (x_r - x_w) + c_w (ẋ_r - ẋ_w)

The seed's Eq. (4) writes the actuator force as f_a = (k_b + k_a)·x_b +
(c_b + c_a)·ẋ_b, i.e. acting on the body's absolute position and velocity.
A spring and a damper mounted between body and wheel can only act on the
suspension deflection x_b − x_w and its rate, which is also what the authors'
code integrates; we follow physics (docs/paper.md).

Integration: over one control step the actuator setting (k_a, c_a) is held, and
the road input is held piecewise constant over ``m`` equal road sub-steps
(``m = 1`` is the seed's set-up: one road sample per 0.01 s step). Each road
sub-step is integrated with classical RK4 on an internal step of at most
`MAX_INTERNAL_DT`; against ``solve_ivp`` at rtol 1e-10 it is accurate to
about 1e-8 m in x_b and 2e-5 m/s² in ẍ_b over 10 s of the seed's roughest road
(tests/test_vehicle_quarter_car.py).

Nonlinear plant (`nonlinear.Nonlinearities`, ``params.nonlinear``, all off by default):
the unilateral tyre, bump stops, a progressive spring and an asymmetric damper add
continuous terms with kinks to F and the tyre force (equations in `vehicle.nonlinear`).
RK4 is only first-order accurate across a kink, so with any term on each internal step
is split at the kinks it crosses (event location): the switching functions (W + T,
d ∓ gap, ḋ) are evaluated at both ends, the step is cut at the secant estimate of the
first zero and the rest re-stepped, up to `MAX_SPLITS` times, so the kink falls within
`SPLIT_TOL`·h of a step boundary. Against ``solve_ivp`` with events (mode-switched
right-hand sides, rtol 1e-12) on a hump that lifts the wheel off and drives the
suspension into both stops the error stays near the linear model's
(tests/test_vehicle_nonlinear.py). With every term off the kernels run the linear
arithmetic unchanged, to the bit.

Parameters per car: the kernels read m_b, m_w, k_b, c_b, k_w, c_w (and the nonlinear
terms) from rows of a table (`Rows`), one row shared by the batch or one per car, so
the envs can draw parameters per episode (`vehicle.spread`) through the same kernel.

The kernels are compiled with numba: a 4-state RK4 per env is a few hundred
flops, far below numpy's per-call overhead at the batch sizes RL uses. The nominal path
(the linear model, one parameter row for the batch) steps `BLOCK` cars at a time with the
cars in the innermost loop (`block_substep`), which the compiler turns into SIMD
arithmetic: the same `rk4_nb` per car, the same numbers to the bit, about five times the
per-car loop's speed on one core.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import NamedTuple

import numba
import numpy as np

from .jit_cache import kernel_array, read_only
from .nonlinear import suspension_extra, tyre_contact
from .params import QuarterCarParams
from .threads import pick_kernel

MAX_INTERNAL_DT = 2.0e-3
"""Largest internal RK4 step [s]: wheel-hop ω·h ≈ 0.12 keeps RK4's error ≪ 1e-6 m."""

PARALLEL_MIN_ENVS = 512
"""Batches at least this large run the threaded kernel; smaller ones the serial one."""


def suspension_force_term(d, d_dot, K, C):
    """Force of a spring K and damper C in parallel on the body, −K·d − C·ḋ [N].

    The one statement of the suspension law; scalars, numpy arrays or torch tensors.
    """
    return -K * d - C * d_dot


def make_derivative(force, extra=suspension_extra, contact=tyre_contact):
    """The equations of motion for a suspension law ``force(d, ḋ, K, C)``.

    Built once from `suspension_force_term` in plain Python (`derivative`) and once from its
    numba form (`derivative_nb`); numba needs compiled callees, hence the factory. `extra`
    and `contact` are the nonlinear terms (`nonlinear.suspension_extra`, `tyre_contact`).
    """

    def derivative(x_b, x_w, v_b, v_w, K, C, f_r, m_b, m_w, k_w, c_w, nl=None, u=None):
        """The quarter car's equations of motion, written once.

        Every form of the model is built from this function: the numba RK4 kernel
        (`step`), the numpy reference `derivatives`, and the oracle's torch forward
        pass and its adjoint (`agents.oracle.dynamics`). Works on floats (numba),
        numpy arrays and torch tensors alike (the nonlinear terms: floats and numpy).

        Parameters
        ----------
        x_b, x_w, v_b, v_w : state [m, m, m/s, m/s]
        K, C : total suspension stiffness k_b + k_a [N/m] and damping c_b + c_a [N·s/m]
        f_r : the road's force on the wheel k_w·x_r + c_w·ẋ_r [N]
        m_b, m_w, k_w, c_w : parameters (`QuarterCarParams`)
        nl : None (the linear model) or a row of `nonlinear.KERNEL_COLUMNS`
            The nonlinear terms: added to the suspension force, the tyre made unilateral.
        u : None or the force actuator's force on the body [N] (−u on the wheel)

        Returns
        -------
        (ẋ_b, ẋ_w, ẍ_b, ẍ_w)
        """
        F = force(x_b - x_w, v_b - v_w, K, C)
        if u is not None:
            F = F + u
        if nl is None:
            return v_b, v_w, F / m_b, (-F + f_r - k_w * x_w - c_w * v_w) / m_w
        F = F + extra(x_b - x_w, v_b - v_w, nl)
        return v_b, v_w, F / m_b, (-F + contact(f_r - k_w * x_w - c_w * v_w, nl)) / m_w

    return derivative


derivative = make_derivative(suspension_force_term)
"""The quarter car's equations of motion on floats, numpy arrays or torch tensors."""

STATE_NAMES = ("x_b", "x_w", "v_b", "v_w")
"""The state's components in the step's order (`derivative`'s arguments and results)."""


def linear_equations(params: QuarterCarParams):
    """ṡ = f(s, K, C, f_r, u) of one car by `derivative`, every nonlinear term off.

    s (4,) the state; K, C, f_r, u (1,) the total stiffness k_b + k_a [N/m] and damping
    c_b + c_a [N·s/m], the road's force on the wheel k_w·x_r + c_w·ẋ_r [N] and an ideal
    force on the body [N] (−u on the wheel, the force actuator's input). The function
    `vehicle.linear.read_linear` reads the linear model off.
    """
    p = params

    def f(s, K, C, f_r, u):
        return np.array(derivative(s[0], s[1], s[2], s[3], K[0], C[0], f_r[0], p.m_b, p.m_w,
                                   p.k_w, p.c_w, None, u[0]), dtype=np.float64)

    return f


def make_rk4(f):
    """One classical RK4 step of length h for a derivative ``f(x_b, x_w, v_b, v_w, *args)``."""

    def rk4(xb, xw, vb, vw, h, K, C, f_r, m_b, m_w, k_w, c_w, nl=None, u=None):
        k1 = f(xb, xw, vb, vw, K, C, f_r, m_b, m_w, k_w, c_w, nl, u)
        k2 = f(xb + 0.5 * h * k1[0], xw + 0.5 * h * k1[1], vb + 0.5 * h * k1[2],
               vw + 0.5 * h * k1[3], K, C, f_r, m_b, m_w, k_w, c_w, nl, u)
        k3 = f(xb + 0.5 * h * k2[0], xw + 0.5 * h * k2[1], vb + 0.5 * h * k2[2],
               vw + 0.5 * h * k2[3], K, C, f_r, m_b, m_w, k_w, c_w, nl, u)
        k4 = f(xb + h * k3[0], xw + h * k3[1], vb + h * k3[2], vw + h * k3[3], K, C, f_r,
               m_b, m_w, k_w, c_w, nl, u)
        s = h / 6.0
        return (xb + s * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
                xw + s * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
                vb + s * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
                vw + s * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]))

    return rk4


rk4 = make_rk4(derivative)
"""RK4 on `derivative` in plain Python (numpy arrays or torch tensors)."""

_jit = numba.njit(inline="always", cache=True)
suspension_force_nb = _jit(suspension_force_term)
suspension_extra_nb = _jit(suspension_extra)
tyre_contact_nb = _jit(tyre_contact)
derivative_nb = _jit(make_derivative(suspension_force_nb, suspension_extra_nb, tyre_contact_nb))
rk4_nb = _jit(make_rk4(derivative_nb))
"""The same three functions compiled by numba (inlined into the kernels that call them)."""


@numba.njit(inline="always", cache=True)
def midpoint_a_b(xb, xw, vb, vw, xb1, xw1, vb1, vw1, h, K, C, fr, m_b, m_w, k_w, c_w, nl=None,
                 u=None):
    """ẍ_b at the middle of one RK4 step from s to s1, from `derivative`.

    The state there is the step's cubic Hermite interpolant (states and derivatives at
    both ends, the step's K, C and road force held): ½(s + s1) + h/8·(f(s) − f(s1)),
    accurate to h⁴/384 times the state's fourth derivative (about 1e-6 relative at the
    wheel-hop frequency and h = 2 ms; less across a nonlinear term's kink).
    """
    f0 = derivative_nb(xb, xw, vb, vw, K, C, fr, m_b, m_w, k_w, c_w, nl, u)
    f1 = derivative_nb(xb1, xw1, vb1, vw1, K, C, fr, m_b, m_w, k_w, c_w, nl, u)
    q = 0.125 * h
    return derivative_nb(0.5 * (xb + xb1) + q * (f0[0] - f1[0]),
                         0.5 * (xw + xw1) + q * (f0[1] - f1[1]),
                         0.5 * (vb + vb1) + q * (f0[2] - f1[2]),
                         0.5 * (vw + vw1) + q * (f0[3] - f1[3]),
                         K, C, fr, m_b, m_w, k_w, c_w, nl, u)[2]


MAX_SPLITS = 4
"""Most cuts of one internal RK4 step at the nonlinear terms' kinks (`rk4_events`)."""
SPLIT_TOL = 1.0e-6
"""A kink estimated within this fraction of h of the step's start is left in the step."""


@numba.njit(inline="always", cache=True)
def switches(xb, xw, vb, vw, fr, k_w, c_w, nl):
    """The switching functions of the nonlinear terms (a kink where one changes sign):
    W + T (tyre contact), d − gap, d + gap (bump stops), ḋ (asymmetric damper; 0 if the
    damper is symmetric). Absent terms are ±inf or 0 and never switch."""
    d = xb - xw
    return (fr - k_w * xw - c_w * vw + nl[6], d - nl[1], d + nl[1], (vb - vw) * nl[7])


@numba.njit(inline="always", cache=True)
def _crossing(g0, g1):
    """Fraction of the step at the secant estimate of the first sign change, 1 if none."""
    theta = 1.0
    for j in range(4):
        a = g0[j]
        b = g1[j]
        if (a > 0.0 and b < 0.0) or (a < 0.0 and b > 0.0):
            th = a / (a - b)
            if th < theta:
                theta = th
    return theta


@numba.njit(inline="always", cache=True)
def rk4_events(xb, xw, vb, vw, h, K, C, fr, m_b, m_w, k_w, c_w, nl, u):
    """One internal step of length h of the nonlinear model, cut at the kinks it crosses.

    RK4 over the remaining time; if a switching function changes sign, step to the
    secant estimate of its zero instead and repeat from there (up to `MAX_SPLITS` cuts;
    the secant estimates converge on the zero, so the kink ends within `SPLIT_TOL`·h of
    a cut and every RK4 step sees a smooth right-hand side to that precision).
    """
    left = h
    g0 = switches(xb, xw, vb, vw, fr, k_w, c_w, nl)
    for _ in range(MAX_SPLITS):
        xb1, xw1, vb1, vw1 = rk4_nb(xb, xw, vb, vw, left, K, C, fr, m_b, m_w, k_w, c_w, nl, u)
        theta = _crossing(g0, switches(xb1, xw1, vb1, vw1, fr, k_w, c_w, nl))
        if theta >= 1.0 or theta * left <= SPLIT_TOL * h:
            return xb1, xw1, vb1, vw1
        hh = theta * left
        xb, xw, vb, vw = rk4_nb(xb, xw, vb, vw, hh, K, C, fr, m_b, m_w, k_w, c_w, nl, u)
        left -= hh
        g0 = switches(xb, xw, vb, vw, fr, k_w, c_w, nl)
    return rk4_nb(xb, xw, vb, vw, left, K, C, fr, m_b, m_w, k_w, c_w, nl, u)


PARAM_COLUMNS = ("m_b", "m_w", "k_b", "c_b", "k_w", "c_w")
"""Columns of `Rows.p`: the parameters the kernels read per car."""


class Rows(NamedTuple):
    """Parameters in the kernels' form: one row for the whole batch, or one per car."""

    p: np.ndarray
    """(r, 6) in `PARAM_COLUMNS` order."""
    nl: np.ndarray
    """(r, 8) nonlinear terms (`nonlinear.KERNEL_COLUMNS`), or (r, 0) if all are off."""


@functools.lru_cache(maxsize=64)
def _rows_of(params: QuarterCarParams) -> Rows:
    return rows([params])


def rows(params: QuarterCarParams | Sequence[QuarterCarParams]) -> Rows:
    """`Rows` of one parameter set (one shared row, cached) or of one set per car."""
    if isinstance(params, QuarterCarParams):
        return _rows_of(params)
    ps = list(params)
    p = np.array([[getattr(q, c) for c in PARAM_COLUMNS] for q in ps], dtype=np.float64)
    p.setflags(write=False)
    if any(q.nonlinear.active for q in ps):
        nl = np.stack([q.nonlinear.kernel_row(q.c_b, q.static_tyre_load) for q in ps])
    else:
        nl = np.empty((len(ps), 0))
    nl.setflags(write=False)
    return Rows(p, nl)


@numba.njit(cache=True)
def steps_per_substep(h_road: float) -> int:
    """RK4 steps in a road sub-step of h_road seconds: the fewest of at most
    `MAX_INTERNAL_DT` each (the one rule every kernel and every Python caller uses)."""
    return max(1, math.ceil(h_road / MAX_INTERNAL_DT - 1e-9))


def internal_steps(dt: float, substeps: int) -> int:
    """RK4 steps per road sub-step of a control step dt split into `substeps`."""
    return int(steps_per_substep(dt / substeps))


def dense_points(dt: float, substeps: int) -> int:
    """True-time samples of ẍ_b per control step (`step` with dense): one per RK4 step."""
    return substeps * internal_steps(dt, substeps)


def _make_kernel(parallel: bool, general: bool):
    """The batched step; `general` compiles the nonlinear terms and the force actuator in,
    otherwise the kernel is the linear (k_a, c_a) model alone (the nominal path's code)."""
    rng = numba.prange if parallel else range

    @numba.njit(parallel=parallel, cache=True, fastmath=False)
    def kernel(state, k_a, c_a, u, x_r, v_r, P, NL, dt, out, a_b0, dense):
        n = state.shape[0]
        m = x_r.shape[1]
        h_road = dt / m
        n_int = steps_per_substep(h_road)
        h = h_road / n_int
        want = dense.shape[1] > 0                  # true-time ẍ_b asked for: (n, m·n_int)
        shared = P.shape[0] == 1                   # one parameter row for every car
        nonlin = False
        force_on = False
        if general:
            nonlin = NL.shape[1] > 0               # any nonlinear term on
            force_on = u.shape[0] > 0              # the force actuator: u (n,) [N]
        no_nl = NL[0, :0]
        for i in rng(n):
            r = 0 if shared else np.int64(i)     # one int type (a prange index is unsigned)
            m_b, m_w, k_b, c_b, k_w, c_w = P[r, 0], P[r, 1], P[r, 2], P[r, 3], P[r, 4], P[r, 5]
            K = k_b + k_a[i]
            C = c_b + c_a[i]
            xb = state[i, 0]
            xw = state[i, 1]
            vb = state[i, 2]
            vw = state[i, 3]
            ui = u[i] if force_on else 0.0
            nl = NL[r] if nonlin else no_nl
            if nonlin:
                a_b0[i] = derivative_nb(xb, xw, vb, vw, K, C, 0.0, m_b, m_w, k_w, c_w, nl, ui)[2]
            elif force_on:
                a_b0[i] = (suspension_force_nb(xb - xw, vb - vw, K, C) + ui) / m_b
            else:
                a_b0[i] = suspension_force_nb(xb - xw, vb - vw, K, C) / m_b
            q = 0
            for j in range(m):
                fr = k_w * x_r[i, j] + c_w * v_r[i, j]      # road force held over the sub-step
                for _ in range(n_int):
                    if nonlin:
                        xb1, xw1, vb1, vw1 = rk4_events(xb, xw, vb, vw, h, K, C, fr, m_b, m_w,
                                                        k_w, c_w, nl, ui)
                        if want:
                            dense[i, q] = midpoint_a_b(xb, xw, vb, vw, xb1, xw1, vb1, vw1, h,
                                                       K, C, fr, m_b, m_w, k_w, c_w, nl, ui)
                    elif force_on:
                        xb1, xw1, vb1, vw1 = rk4_nb(xb, xw, vb, vw, h, K, C, fr, m_b, m_w, k_w,
                                                    c_w, None, ui)
                        if want:
                            dense[i, q] = midpoint_a_b(xb, xw, vb, vw, xb1, xw1, vb1, vw1, h,
                                                       K, C, fr, m_b, m_w, k_w, c_w, None, ui)
                    else:
                        xb1, xw1, vb1, vw1 = rk4_nb(xb, xw, vb, vw, h, K, C, fr, m_b, m_w, k_w,
                                                    c_w)
                        if want:
                            dense[i, q] = midpoint_a_b(xb, xw, vb, vw, xb1, xw1, vb1, vw1, h,
                                                       K, C, fr, m_b, m_w, k_w, c_w)
                    if want:
                        q += 1
                    xb, xw, vb, vw = xb1, xw1, vb1, vw1
            out[i, 0] = xb
            out[i, 1] = xw
            out[i, 2] = vb
            out[i, 3] = vw

    return kernel


BLOCK = 128
"""Cars the blocked kernel (`_make_blocked`) steps together [-]."""


@numba.njit(inline="always", cache=True)
def block_scratch():
    """Per-block working arrays of the blocked kernels: x_b, x_w, ẋ_b, ẋ_w, K, C and the road
    force of each lane, `BLOCK` long each (separate arrays, which the compiler vectorises)."""
    return (np.empty(BLOCK), np.empty(BLOCK), np.empty(BLOCK), np.empty(BLOCK),
            np.empty(BLOCK), np.empty(BLOCK), np.empty(BLOCK))


@numba.njit(inline="always", cache=True)
def block_substep(XB, XW, VB, VW, KK, CC, FR, L, h, n_int, m_b, m_w, k_w, c_w, dense, b0, q):
    """`n_int` RK4 steps of length h (`rk4_nb`) of lanes 0..L−1 of one block of the linear
    model with one parameter set, the road force FR held; lane l is car b0 + l. The lanes are
    the innermost loop, so the compiler runs them in SIMD registers, each lane with the same
    operations in the same order as the per-car kernel (the same numbers, to the bit). With
    dense (n, q) columns, ẍ_b at each step's middle (`midpoint_a_b`) goes to column q, q + 1,
    …; returns the next column."""
    want = dense.shape[1] > 0
    for _ in range(n_int):
        if want:
            for l in range(L):
                xb1, xw1, vb1, vw1 = rk4_nb(XB[l], XW[l], VB[l], VW[l], h, KK[l], CC[l], FR[l],
                                            m_b, m_w, k_w, c_w)
                dense[b0 + l, q] = midpoint_a_b(XB[l], XW[l], VB[l], VW[l], xb1, xw1, vb1, vw1,
                                                h, KK[l], CC[l], FR[l], m_b, m_w, k_w, c_w)
                XB[l] = xb1
                XW[l] = xw1
                VB[l] = vb1
                VW[l] = vw1
            q += 1
        else:
            for l in range(L):
                xb1, xw1, vb1, vw1 = rk4_nb(XB[l], XW[l], VB[l], VW[l], h, KK[l], CC[l], FR[l],
                                            m_b, m_w, k_w, c_w)
                XB[l] = xb1
                XW[l] = xw1
                VB[l] = vb1
                VW[l] = vw1
    return q


def _make_blocked(parallel: bool):
    """The linear (k_a, c_a) step of a batch with one parameter row, `BLOCK` cars at a time
    (`block_substep`): the kernel of the nominal path, about five times the per-car loop's
    speed on one core (benchmarks/bench_env.py), the same numbers to the bit."""
    rng = numba.prange if parallel else range

    @numba.njit(parallel=parallel, cache=True, fastmath=False)
    def kernel(state, k_a, c_a, u, x_r, v_r, P, NL, dt, out, a_b0, dense):
        n = state.shape[0]
        m = x_r.shape[1]
        h_road = dt / m
        n_int = steps_per_substep(h_road)
        h = h_road / n_int
        m_b, m_w, k_b, c_b, k_w, c_w = P[0, 0], P[0, 1], P[0, 2], P[0, 3], P[0, 4], P[0, 5]
        for blk in rng((n + BLOCK - 1) // BLOCK):
            b0 = blk * BLOCK
            L = min(BLOCK, n - b0)
            XB, XW, VB, VW, KK, CC, FR = block_scratch()
            for l in range(L):
                i = b0 + l
                XB[l] = state[i, 0]
                XW[l] = state[i, 1]
                VB[l] = state[i, 2]
                VW[l] = state[i, 3]
                KK[l] = k_b + k_a[i]
                CC[l] = c_b + c_a[i]
                a_b0[i] = suspension_force_nb(XB[l] - XW[l], VB[l] - VW[l], KK[l], CC[l]) / m_b
            q = 0
            for j in range(m):
                for l in range(L):
                    FR[l] = k_w * x_r[b0 + l, j] + c_w * v_r[b0 + l, j]
                q = block_substep(XB, XW, VB, VW, KK, CC, FR, L, h, n_int, m_b, m_w, k_w, c_w,
                                  dense, b0, q)
            for l in range(L):
                i = b0 + l
                out[i, 0] = XB[l]
                out[i, 1] = XW[l]
                out[i, 2] = VB[l]
                out[i, 3] = VW[l]

    return kernel


_serial_kernel = _make_kernel(False, False)
_parallel_kernel = _make_kernel(True, False)
_serial_general = _make_kernel(False, True)
_parallel_general = _make_kernel(True, True)
_serial_blocked = _make_blocked(False)
_parallel_blocked = _make_blocked(True)

OUTPUT_ROWS = ("a_b", "deflection", "suspension_force", "actuator_force", "actuator_power",
               "tyre_force", "lift_off", "bump_stop")
"""Rows of `outputs_kernel`'s result."""
NONLINEAR_OUTPUTS = ("lift_off", "bump_stop")
"""The rows that only mean something with nonlinear terms on (0 otherwise)."""


@numba.njit(inline="always", cache=True)
def linear_outputs(xw, vw, d, d_dot, k_a, c_a, x_r, v_r, k_b, c_b, k_w, c_w):
    """The linear plant's suspension force F on the body, its controlled part F_a (the
    spring k_a and damper c_a) and the dynamic tyre force k_w(x_r − x_w) + c_w(ẋ_r − ẋ_w)
    [N] of one car at deflection d, rate ḋ (`outputs_kernel`; the envs' fused step)."""
    f_s = suspension_force_nb(d, d_dot, k_b + k_a, c_b + c_a)
    f_a = suspension_force_nb(d, d_dot, k_a, c_a)
    return f_s, f_a, k_w * (x_r - xw) + c_w * (v_r - vw)


@numba.njit(cache=True)
def outputs_kernel(state, c_a, k_a, u, x_r, v_r, use_v_r, P, NL, out):
    """Every output of one instant in one pass, out (8, n) in `OUTPUT_ROWS` order.

    ẍ_b = F/m_b, d = x_b − x_w, F (suspension, on the body, with the nonlinear terms),
    F_a (the controlled part: the spring and damper's, or the force actuator's u if u has
    n entries), F_a·ḋ, the dynamic tyre force k_w(x_r − x_w) +
    c_w(ẋ_r − ẋ_w) (ẋ_r = 0 unless `use_v_r`; with the unilateral tyre never below −W),
    and two flags (1.0/0.0): the wheel off the road (W + k_w(x_r − x_w) + c_w(ẋ_r − ẋ_w)
    < 0) and a bump stop engaged (|d| > gap).
    """
    shared = P.shape[0] == 1
    nonlin = NL.shape[1] > 0
    force_on = u.shape[0] > 0
    for i in range(state.shape[0]):
        r = 0 if shared else i
        m_b, k_b, c_b, k_w, c_w = P[r, 0], P[r, 2], P[r, 3], P[r, 4], P[r, 5]
        d = state[i, 0] - state[i, 1]
        d_dot = state[i, 2] - state[i, 3]
        v = v_r[i] if use_v_r else 0.0
        f_s, f_a, t = linear_outputs(state[i, 1], state[i, 3], d, d_dot, k_a[i], c_a[i],
                                     x_r[i], v, k_b, c_b, k_w, c_w)
        if force_on:
            f_a = u[i]
            f_s = f_s + f_a
        lift = 0.0
        stop = 0.0
        if nonlin:
            nl = NL[r]
            f_s = f_s + suspension_extra_nb(d, d_dot, nl)
            lift = 1.0 if t + nl[6] < 0.0 else 0.0
            stop = 1.0 if abs(d) > nl[1] else 0.0
            t = tyre_contact_nb(t, nl)
        out[0, i] = f_s / m_b
        out[1, i] = d
        out[2, i] = f_s
        out[3, i] = f_a
        out[4, i] = f_a * d_dot
        out[5, i] = t
        out[6, i] = lift
        out[7, i] = stop


def _as_road(x: np.ndarray | float, n: int, name: str) -> np.ndarray:
    """Road input as a C-contiguous float64 array of shape (n, m)."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0:
        a = np.full((n, 1), float(a))
    elif a.ndim == 1:
        a = a.reshape(n, 1) if a.shape[0] == n else np.broadcast_to(a, (n, a.shape[0]))
    if a.shape[0] != n or a.ndim != 2 or a.shape[1] < 1:
        raise ValueError(f"{name} has shape {np.shape(x)}: must be (n,) or (n, m) with n = {n}")
    return kernel_array(a)


def step(state: np.ndarray, k_a: np.ndarray, c_a: np.ndarray, x_r: np.ndarray,
         params: QuarterCarParams | Rows, dt: float, v_r: np.ndarray | None = None,
         dense: bool = False, u: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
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
    params : QuarterCarParams or Rows
        One parameter set for the batch, or `Rows` (`rows`) with one row per car.
    dt : float
        Control step [s].
    v_r : ndarray, same shape as x_r, optional
        Road velocity [m/s], only felt through c_w; zero if omitted.
    dense : bool
        Also return ẍ_b in true time: one value per internal RK4 step, at its middle.
    u : ndarray, shape (n,) or scalar, optional
        A force actuator's force [N] on the body (−u on the wheel), held over the step, in
        parallel with k_a, c_a (the force actuator sets those to 0); None = none.

    Returns
    -------
    next_state : ndarray, shape (n, 4)
    a_b : ndarray, shape (n,)
        Body acceleration ẍ_b [m/s²] at the start of the step, with this step's
        (k_a, c_a) applied (the seed's sample).
    a_b_dense : ndarray, shape (n, q), only if `dense`
        ẍ_b [m/s²] at t + (j + ½)·dt/q, j = 0..q−1, q = `dense_points(dt, m)`: the middle
        of each internal RK4 step (`midpoint_a_b`). Their mean is the midpoint rule of
        the step's time average; every sample stands for dt/q of time.
    """
    state = kernel_array(state)
    if state.ndim != 2 or state.shape[1] != 4:
        raise ValueError(f"state has shape {state.shape}: must be (n, 4)")
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt = {dt!r}: must be a finite number > 0")
    n = state.shape[0]
    k_a = kernel_array(k_a, (n,))
    c_a = kernel_array(c_a, (n,))
    x_r = _as_road(x_r, n, "x_r")
    v_r = np.zeros_like(x_r) if v_r is None else _as_road(v_r, n, "v_r")
    if v_r.shape != x_r.shape:
        raise ValueError(f"v_r has shape {v_r.shape}: must match x_r {x_r.shape}")
    out = np.empty_like(state)
    a_b = np.empty(n)
    a_dense = np.empty((n, dense_points(dt, x_r.shape[1]) if dense else 0))
    table = _table(params, n)
    u = NO_FORCE if u is None else kernel_array(u, (n,))
    if table.nl.shape[1] or u.shape[0]:
        kernel = pick_kernel(n, _serial_general, _parallel_general, PARALLEL_MIN_ENVS,
                             work=x_r.shape[1])
    elif table.p.shape[0] == 1:
        kernel = pick_kernel(n, _serial_blocked, _parallel_blocked, PARALLEL_MIN_ENVS,
                             work=x_r.shape[1])
    else:
        kernel = pick_kernel(n, _serial_kernel, _parallel_kernel, PARALLEL_MIN_ENVS,
                             work=x_r.shape[1])
    kernel(state, k_a, c_a, u, x_r, v_r, read_only(table.p), read_only(table.nl), float(dt),
           out, a_b, a_dense)
    return (out, a_b, a_dense) if dense else (out, a_b)


NO_FORCE = np.empty(0)
"""``u`` of the kernels without a force actuator."""


def _table(params: QuarterCarParams | Rows, n: int) -> Rows:
    """The `Rows` of `params`, checked against a batch of n cars."""
    table = params if isinstance(params, Rows) else rows(params)
    if table.p.shape[0] not in (1, n) or table.nl.shape[0] != table.p.shape[0]:
        raise ValueError(f"parameter rows {table.p.shape[0]} (nonlinear {table.nl.shape[0]}): "
                         f"must be 1 or the batch's {n}")
    return table


def derivatives(state: np.ndarray, k_a: np.ndarray | float, c_a: np.ndarray | float,
                x_r: np.ndarray | float, params: QuarterCarParams,
                v_r: np.ndarray | float = 0.0) -> np.ndarray:
    """Time derivative of the state, shape (n, 4): `derivative` on numpy arrays (the
    reference for tests and solve_ivp), with the nonlinear terms of ``params.nonlinear``."""
    s = np.atleast_2d(np.asarray(state, dtype=np.float64))
    p = params
    f_r = p.k_w * np.asarray(x_r, dtype=np.float64) + p.c_w * np.asarray(v_r, dtype=np.float64)
    out = derivative(s[:, 0], s[:, 1], s[:, 2], s[:, 3], p.k_b + np.asarray(k_a),
                     p.c_b + np.asarray(c_a), f_r, p.m_b, p.m_w, p.k_w, p.c_w, _nl(p))
    return np.stack(np.broadcast_arrays(*out), axis=-1)


def suspension_force(state: np.ndarray, k_a: np.ndarray | float, c_a: np.ndarray | float,
                     params: QuarterCarParams) -> np.ndarray:
    """Suspension force on the body F = −(k_b + k_a)(x_b − x_w) − (c_b + c_a)(ẋ_b − ẋ_w) [N],
    plus the nonlinear terms of ``params.nonlinear`` if any."""
    s = np.atleast_2d(state)
    d, d_dot = s[:, 0] - s[:, 1], s[:, 2] - s[:, 3]
    f = suspension_force_term(d, d_dot, params.k_b + k_a, params.c_b + c_a)
    nl = _nl(params)
    return f if nl is None else f + suspension_extra(d, d_dot, nl)


def actuator_force(state: np.ndarray, k_a: np.ndarray | float, c_a: np.ndarray | float
                   ) -> np.ndarray:
    """The controlled part of the suspension force, −k_a(x_b − x_w) − c_a(ẋ_b − ẋ_w) [N]."""
    s = np.atleast_2d(state)
    return suspension_force_term(s[:, 0] - s[:, 1], s[:, 2] - s[:, 3], k_a, c_a)


def tyre_force(state: np.ndarray, x_r: np.ndarray | float, params: QuarterCarParams,
               v_r: np.ndarray | float = 0.0) -> np.ndarray:
    """Dynamic tyre force k_w(x_r − x_w) + c_w(ẋ_r − ẋ_w) [N] (positive pushes the wheel up);
    with the unilateral tyre (``params.nonlinear.tyre_lift_off``) never below −W."""
    s = np.atleast_2d(state)
    t = params.k_w * (x_r - s[:, 1]) + params.c_w * (v_r - s[:, 3])
    nl = _nl(params)
    return t if nl is None else tyre_contact(t, nl)


def _nl(params: QuarterCarParams) -> np.ndarray | None:
    """The nonlinear row of `params` (`nonlinear.KERNEL_COLUMNS`), None if all terms are off."""
    table = rows(params)
    return table.nl[0] if table.nl.shape[1] else None
