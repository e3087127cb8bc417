"""A rigid sprung body on C suspension corners: the equations of the half and full car.

The body has D degrees of freedom q = (z, θ[, φ]) in the axes of ISO 8855 (x forward,
y to the left, z up, rotations right-handed about them), small angles: heave z [m] of
the centre of gravity (up positive), pitch θ [rad] about y (positive nose down) and, for
the full car, roll φ [rad] about x (positive right side down, left side up). A body
point at (x, y) from the centre of gravity therefore moves up by

    z_P = z + PITCH_ARM·x·θ + ROLL_ARM·y·φ = z − x·θ + y·φ      (`point_lever`),

and corner c at (x_c, y_c) by z_corner = T q, T[c] = (1, −x_c, y_c)[:D]. The state, the
outputs, the linear model and every controller read this one convention (T and the seat's
lever are the only places the sign enters); docs/guide/physics.md tabulates each signal.

Each corner has a wheel (mass m_w, vertical z_w) and, between body and wheel,
the passive spring k_s and damper c_s in parallel with the controlled k_a and
c_a, acting on the deflection d_c = z_c − z_w,c (as the quarter car); anti-roll
bars couple the left and right deflections of an axle (`k_arb`: a bar of
stiffness k between corners L and R adds −k·(d_L − d_R) to L's suspension force
and +k·(d_L − d_R) to R's). With F_c the suspension force on the body at c:

    F_c = −(k_s + k_a)·d_c − (c_s + c_a)·ḋ_c − Σ_j K_arb[c, j]·d_j
    M q̈ = Tᵀ F,                       M = diag(m_s, I_y[, I_x])
    m_w,c z̈_w,c = −F_c + k_t,c·(x_r,c − z_w,c) + c_t,c·(ẋ_r,c − ż_w,c)

State ``[q (D), z_w (C), q̇ (D), ż_w (C)]``, all from the static equilibrium.
The quarter car is the case D = C = 1, T = [[1]] (tests check both reductions
the half-car issue names).

`make_equations` is the one statement of these equations: the numba RK4 kernel,
the outputs kernel and the numpy reference (`derivatives`, for solve_ivp) are
built from it, and the linear model is read off it (`linear_equations`).

Speed: the equations are built per shape (C, D), so the loops over corners and
DOFs have constant trip counts and unroll, and they run on blocks of `LANES`
cars stored structure-of-arrays (a state block is (S, LANES), cars last): the
loop over the block's cars is the innermost after unrolling, with unit stride,
and compiles to SIMD (AVX2/AVX-512). A full car's step costs about 0.85× the
quarter car's CPU time (benchmarks/bench_vehicles.py, BENCHMARKS.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numba
import numpy as np

from .jit_cache import kernel_array, stable_uuids
from .quarter_car import (
    PARALLEL_MIN_ENVS,
    internal_steps,
    suspension_force_nb,
    suspension_force_term,
)
from .threads import pick_kernel

LANES = 64
"""Cars per block in the kernels (each block's arrays are (rows, LANES), cars last)."""

PITCH_ARM = -1.0
"""Upward displacement of a body point per unit pitch and per metre ahead of the centre of
gravity [m/(rad·m)]: ISO 8855 pitch is a right-handed rotation about y (to the left), so a
positive θ lowers the nose, and a point x ahead moves by −x·θ."""
ROLL_ARM = 1.0
"""Upward displacement per unit roll and per metre to the left [m/(rad·m)]: ISO 8855 roll is
right-handed about x (forward), so a positive φ lowers the right side and lifts a point y to
the left by y·φ."""


def point_lever(x: float, y: float = 0.0, n_dof: int = 3) -> np.ndarray:
    """Upward displacement of the body point at (x, y) [m] from the centre of gravity per
    body DOF (z, θ[, φ]): (1, PITCH_ARM·x, ROLL_ARM·y)[:n_dof], a row of T (x forward, y to
    the left, ISO 8855); the corners' rows and the seat's lever are built with it."""
    return np.array([1.0, PITCH_ARM * x, ROLL_ARM * y][:n_dof])


@dataclass(frozen=True, eq=False)
class Geometry:
    """The arrays the equations need, built once from a car's parameters."""

    T: np.ndarray
    """Corner displacement per body DOF (C, D) [m/m, m/rad]."""
    m_body: np.ndarray
    """Body mass and inertias (D,) [kg, kg·m²]."""
    k_s: np.ndarray
    """Passive spring per corner (C,) [N/m]."""
    c_s: np.ndarray
    """Passive damper per corner (C,) [N·s/m]."""
    m_w: np.ndarray
    """Wheel (unsprung) mass per corner (C,) [kg]."""
    k_t: np.ndarray
    """Tyre stiffness per corner (C,) [N/m]."""
    c_t: np.ndarray
    """Tyre damping per corner (C,) [N·s/m]."""
    k_arb: np.ndarray
    """Anti-roll coupling (C, C) [N/m]: F_arb = −k_arb·d."""

    @property
    def inv_m_body(self) -> np.ndarray:
        """1/m_body (D,) [1/kg, 1/(kg·m²)]."""
        return 1.0 / self.m_body

    @property
    def inv_m_w(self) -> np.ndarray:
        """1/m_w (C,) [1/kg]."""
        return 1.0 / self.m_w

    @property
    def has_arb(self) -> bool:
        """True if any anti-roll coupling is nonzero."""
        return bool(np.any(self.k_arb != 0.0))

    @property
    def n_dof(self) -> int:
        return self.T.shape[1]

    @property
    def n_corners(self) -> int:
        return self.T.shape[0]


def make_equations(force, nc: int, nd: int, jit=None, arb: bool = True, general: bool = False,
                   extra=None, contact=None):
    """(corner_forces, derivative) of a car with `nc` corners and `nd` body DOFs.

    ``force(d, ḋ, K, C)`` is the suspension law. Built once in plain Python (for numpy:
    the reference) and once compiled by `jit` (numba, for the kernels; numba needs
    compiled callees, hence the factory). `nc` and `nd` are constants of the closures so
    the compiled loops over corners and DOFs unroll. Both functions work on a block of B
    cars, structure of arrays: a state block is (S, B), a per-corner block (C, B).
    ``arb=False`` leaves out the anti-roll terms, for a `Geometry` whose `k_arb` is all
    zero (they would subtract 0·d: the same numbers, for a sixth of the work).

    ``general=True`` builds the general form (`step_general`): the parameters per car,
    i.e. blocks inv_m_body (D, B), inv_m_w, k_t, c_t (C, B); a force actuator's force u
    (C, B) on the body at each corner (−u on the wheel); and, if ``nonlin``, the corner's
    nonlinear terms ``extra(d, ḋ, nl)`` and ``contact(T, nl)`` (`vehicle.nonlinear`) from
    its row nl[c, b] of `nonlinear.KERNEL_COLUMNS`. With ``general=False`` those branches
    are not compiled (closure constants), so the nominal kernels run the linear arithmetic.
    """
    jit = jit or (lambda f: f)
    NC, ND, ARB, GEN = int(nc), int(nd), bool(arb), bool(general)
    W0, V0, U0 = ND, ND + NC, 2 * ND + NC       # offsets of z_w, q̇, ż_w in a state

    def corner_forces(s, b, K, C, T, k_arb, F, dfl, dfl_dot, nl=None, u=None, nonlin=False):
        """Car b of the block: suspension force on the body F, deflection d and ḋ per
        corner, into F[:, b], dfl[:, b], dfl_dot[:, b]."""
        for c in range(NC):
            z = -s[W0 + c, b]
            v = -s[U0 + c, b]
            for d in range(ND):
                z += T[c, d] * s[d, b]
                v += T[c, d] * s[V0 + d, b]
            dfl[c, b] = z
            dfl_dot[c, b] = v
            F[c, b] = force(z, v, K[c, b], C[c, b])
            if GEN:
                F[c, b] += u[c, b]
                if nonlin:
                    F[c, b] += extra(z, v, nl[c, b])
        if ARB:
            for c in range(NC):
                for j in range(NC):
                    F[c, b] -= k_arb[c, j] * dfl[j, b]

    corner_forces = jit(corner_forces)

    def derivative(s, K, C, f_r, T, inv_m_body, inv_m_w, k_t, c_t, k_arb, scratch, out,
                   nl=None, u=None, nonlin=False):
        """ṡ of a block of cars into `out`: the module's equations, written once.

        s : (S, B) states ``[q, z_w, q̇, ż_w]``; K, C : (C, B) total stiffness k_s + k_a
        [N/m] and damping c_s + c_a [N·s/m] per corner; f_r : (C, B) road force
        k_t·x_r + c_t·ẋ_r [N]; inv_m_body (D,), inv_m_w (C,): 1/m_body, 1/m_w; the rest
        from `Geometry`; scratch : (3, C, B) work space, left holding F, d and ḋ. Plain
        loops, so that numba compiles them into the kernels and numpy runs the same lines
        for the reference. The general form (``general``): the parameters per car, (D, B)
        and (C, B); nl (C, B, 8) the nonlinear rows, u (C, B) the force actuator [N].
        """
        F, dfl, dfl_dot = scratch[0], scratch[1], scratch[2]
        for b in range(s.shape[1]):
            if GEN:
                corner_forces(s, b, K, C, T, k_arb, F, dfl, dfl_dot, nl, u, nonlin)
            else:
                corner_forces(s, b, K, C, T, k_arb, F, dfl, dfl_dot)
            for d in range(ND):
                acc = 0.0
                for c in range(NC):
                    acc += T[c, d] * F[c, b]
                out[d, b] = s[V0 + d, b]
                if GEN:
                    out[V0 + d, b] = acc * inv_m_body[d, b]
                else:
                    out[V0 + d, b] = acc * inv_m_body[d]
            for c in range(NC):
                out[W0 + c, b] = s[U0 + c, b]
                if GEN and nonlin:
                    t = f_r[c, b] - k_t[c, b] * s[W0 + c, b] - c_t[c, b] * s[U0 + c, b]
                    out[U0 + c, b] = (-F[c, b] + contact(t, nl[c, b])) * inv_m_w[c, b]
                elif GEN:
                    out[U0 + c, b] = (-F[c, b] + f_r[c, b] - k_t[c, b] * s[W0 + c, b]
                                      - c_t[c, b] * s[U0 + c, b]) * inv_m_w[c, b]
                else:
                    out[U0 + c, b] = (-F[c, b] + f_r[c, b] - k_t[c] * s[W0 + c, b]
                                      - c_t[c] * s[U0 + c, b]) * inv_m_w[c]

    return corner_forces, jit(derivative)


@cache
def _reference(nc: int, nd: int, general: bool = False):
    """`make_equations` in plain Python (numpy arrays); ``general``: its general form."""
    return make_equations(suspension_force_term, nc, nd, general=general)


@cache
def _kernels(nc: int, nd: int, arb: bool):
    """The compiled step kernels (serial, threaded) and outputs kernel of one shape (with or
    without anti-roll bars), built on first use (compiled, or loaded from numba's cache)."""
    _, derivative_nb = make_equations(suspension_force_nb, nc, nd,
                                      numba.njit(cache=True, inline="always"), arb)
    S = 2 * (nc + nd)
    V0 = nd + nc

    @numba.njit(cache=True, inline="always")
    def axpy(out, s, a, k):
        """out = s + a·k over a block."""
        for r in range(S):
            for b in range(LANES):
                out[r, b] = s[r, b] + a * k[r, b]

    @numba.njit(cache=True, inline="always")
    def rk4(s, h, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb, k1, k2, k3, k4, tmp, scratch):
        """One classical RK4 step of `derivative` on a block, in place on s."""
        derivative_nb(s, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb, scratch, k1)
        axpy(tmp, s, 0.5 * h, k1)
        derivative_nb(tmp, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb, scratch, k2)
        axpy(tmp, s, 0.5 * h, k2)
        derivative_nb(tmp, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb, scratch, k3)
        axpy(tmp, s, h, k3)
        derivative_nb(tmp, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb, scratch, k4)
        h6 = h / 6.0
        for r in range(S):
            for b in range(LANES):
                s[r, b] = s[r, b] + h6 * (k1[r, b] + 2.0 * k2[r, b] + 2.0 * k3[r, b] + k4[r, b])

    @numba.njit(cache=True, inline="always")
    def midpoint(s0, s1, h, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb, f0, f_mid, tmp,
                 scratch):
        """ṡ at the middle of one RK4 step from s0 to s1, into f_mid (f0 is work space).

        The state there is the step's cubic Hermite interpolant, ½(s0 + s1) + h/8·(f(s0) −
        f(s1)) (the road force and setting held): the same rule as the quarter car's.
        """
        derivative_nb(s0, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb, scratch, f0)
        derivative_nb(s1, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb, scratch, f_mid)
        for r in range(S):
            for b in range(LANES):
                tmp[r, b] = 0.5 * (s0[r, b] + s1[r, b]) + 0.125 * h * (f0[r, b] - f_mid[r, b])
        derivative_nb(tmp, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb, scratch, f_mid)

    @numba.njit(cache=True, inline="always")
    def load_block(state, c_a, k_a, k_s, c_s, i0, nb, s, K, C):
        """Cars i0 … i0 + nb − 1 into a block (state s, total K and C); idle lanes at rest
        with the passive suspension."""
        for c in range(nc):
            for b in range(LANES):
                K[c, b] = k_s[c]
                C[c, b] = c_s[c]
            for b in range(nb):
                K[c, b] += k_a[i0 + b, c]
                C[c, b] += c_a[i0 + b, c]
        for r in range(S):
            for b in range(LANES):
                s[r, b] = 0.0
        for b in range(nb):
            for r in range(S):
                s[r, b] = state[i0 + b, r]

    def make_step(parallel: bool):
        rng = numba.prange if parallel else range

        @numba.njit(parallel=parallel, cache=True)
        def kernel(state, c_a, k_a, x_r, v_r, use_v_r, T, inv_m, k_s, c_s, inv_m_w, k_t, c_t,
                   k_arb, dt, n_int, out, dense):
            n = state.shape[0]
            m = x_r.shape[2]
            h = dt / m / n_int
            want = dense.shape[2] > 0          # true-time body accelerations: (n, D, m·n_int)
            for blk in rng((n + LANES - 1) // LANES):
                i0 = blk * LANES
                nb = min(LANES, n - i0)        # cars in this block
                K = np.empty((nc, LANES))
                C = np.empty((nc, LANES))
                f_r = np.zeros((nc, LANES))
                s = np.empty((S, LANES))
                s0 = np.empty((S, LANES))
                k1 = np.empty((S, LANES))
                k2 = np.empty((S, LANES))
                k3 = np.empty((S, LANES))
                k4 = np.empty((S, LANES))
                tmp = np.empty((S, LANES))
                scratch = np.empty((3, nc, LANES))
                load_block(state, c_a, k_a, k_s, c_s, i0, nb, s, K, C)
                q = 0
                for j in range(m):
                    for c in range(nc):              # road force held over the sub-step
                        for b in range(nb):
                            f_r[c, b] = k_t[c] * x_r[i0 + b, c, j]
                        if use_v_r:
                            for b in range(nb):
                                f_r[c, b] += c_t[c] * v_r[i0 + b, c, j]
                    for _ in range(n_int):
                        if want:
                            s0[:, :] = s             # the step's start
                        rk4(s, h, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb, k1, k2, k3,
                            k4, tmp, scratch)
                        if want:
                            midpoint(s0, s, h, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb,
                                     k1, k2, tmp, scratch)
                            for d in range(nd):
                                for b in range(nb):
                                    dense[i0 + b, d, q] = k2[V0 + d, b]
                            q += 1
                for b in range(nb):
                    for r in range(S):
                        out[i0 + b, r] = s[r, b]

        return kernel

    @numba.njit(cache=True)
    def outputs(state, c_a, k_a, x_r, v_r, use_v_r, T, inv_m, k_s, c_s, inv_m_w, k_t, c_t,
                k_arb, seat, corner, body):
        """Every signal of one instant in one pass of `derivative`: corner (7, n, C) rows
        d, F, F_a, F_a·ḋ, tyre force, body-point velocity T q̇, acceleration T q̈;
        body (D + 1, n) rows q̈ and the seat's acceleration."""
        n = state.shape[0]
        K = np.empty((nc, LANES))
        C = np.empty((nc, LANES))
        f_r = np.zeros((nc, LANES))
        s = np.empty((S, LANES))
        ds = np.empty((S, LANES))
        scratch = np.empty((3, nc, LANES))
        for blk in range((n + LANES - 1) // LANES):
            i0 = blk * LANES
            nb = min(LANES, n - i0)
            load_block(state, c_a, k_a, k_s, c_s, i0, nb, s, K, C)
            derivative_nb(s, K, C, f_r, T, inv_m, inv_m_w, k_t, c_t, k_arb, scratch, ds)
            for d in range(nd):
                for b in range(nb):
                    body[d, i0 + b] = ds[V0 + d, b]
            for b in range(nb):
                a_seat = 0.0
                for d in range(nd):
                    a_seat += seat[d] * ds[V0 + d, b]
                body[nd, i0 + b] = a_seat
            for c in range(nc):
                for b in range(nb):
                    i = i0 + b
                    dfl, dfl_dot = scratch[1, c, b], scratch[2, c, b]
                    f_a = suspension_force_nb(dfl, dfl_dot, k_a[i, c], c_a[i, c])
                    v_c = 0.0
                    a_c = 0.0
                    for d in range(nd):
                        v_c += T[c, d] * s[V0 + d, b]
                        a_c += T[c, d] * ds[V0 + d, b]
                    v_rel = (v_r[i, c] if use_v_r else 0.0) - s[V0 + nd + c, b]
                    corner[0, i, c] = dfl
                    corner[1, i, c] = scratch[0, c, b]
                    corner[2, i, c] = f_a
                    corner[3, i, c] = f_a * dfl_dot
                    corner[4, i, c] = k_t[c] * (x_r[i, c] - s[nd + c, b]) + c_t[c] * v_rel
                    corner[5, i, c] = v_c
                    corner[6, i, c] = a_c

    return stable_uuids(make_step(False), make_step(True), outputs)  # cacheable closures


def step(state: np.ndarray, c_a: np.ndarray, k_a: np.ndarray, x_r: np.ndarray,
         v_r: np.ndarray | None, g: Geometry, dt: float, dense: bool = False
         ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Advance a batch of cars by one control step (setting held, road held per sub-step).

    Parameters
    ----------
    state : (n, S); c_a, k_a : (n, C) [N·s/m, N/m]; x_r, v_r : (n, C, m) road height [m]
    and velocity [m/s] per corner and sub-step (v_r None: zero), any strides; g : Geometry;
    dt [s]; dense : also return the body's accelerations q̈ (n, D, q) at the middle of each
    of the q internal RK4 steps (true time, as the quarter car's `step`).
    """
    state = kernel_array(state)
    n, S = state.shape
    nc = g.n_corners
    x_r = kernel_array(x_r)
    use_v_r = v_r is not None
    v_r = kernel_array(v_r) if use_v_r else x_r
    if x_r.ndim != 3 or x_r.shape[:2] != (n, nc) or v_r.shape != x_r.shape:
        raise ValueError(f"x_r has shape {x_r.shape}: must be ({n}, {nc}, m)")
    out = np.empty_like(state)
    m = x_r.shape[2]
    n_int = internal_steps(dt, m)
    acc = np.empty((n, g.n_dof, m * n_int if dense else 0))
    serial, parallel, _ = _kernels(nc, g.n_dof, g.has_arb)
    kernel = pick_kernel(n, serial, parallel, PARALLEL_MIN_ENVS, work=m)
    kernel(state, kernel_array(c_a), kernel_array(k_a), x_r, v_r, use_v_r, g.T, g.inv_m_body,
           g.k_s, g.c_s, g.inv_m_w, g.k_t, g.c_t, g.k_arb, float(dt), n_int, out, acc)
    return (out, acc) if dense else out


def derivatives(state: np.ndarray, c_a: np.ndarray, k_a: np.ndarray, x_r: np.ndarray,
                g: Geometry, v_r: np.ndarray | float = 0.0) -> np.ndarray:
    """ṡ of one car (S,) by `derivative` run as plain Python: the reference for solve_ivp."""
    s = np.asarray(state, dtype=np.float64)
    nc = g.n_corners

    def col(x):                                  # a per-corner value as a (C, 1) block
        return np.broadcast_to(np.asarray(x, dtype=np.float64), (nc,)).reshape(nc, 1)

    out = np.empty((s.shape[0], 1))
    _, derivative = _reference(nc, g.n_dof)
    derivative(s.reshape(-1, 1), col(g.k_s) + col(k_a), col(g.c_s) + col(c_a),
               col(g.k_t) * col(x_r) + col(g.c_t) * col(v_r), g.T, g.inv_m_body, g.inv_m_w,
               g.k_t, g.c_t, g.k_arb, np.empty((3, nc, 1)), out)
    return out[:, 0]


def linear_equations(g: Geometry):
    """ṡ = f(s, K, C, f_r, u) of one car by `derivative`, every nonlinear term off.

    s (S,) the state; K, C, f_r, u (C,) per corner the total stiffness k_s + k_a [N/m] and
    damping c_s + c_a [N·s/m], the road's force on the wheel k_t·x_r + c_t·ẋ_r [N] and an
    ideal force on the body [N] (−u on the wheel). `derivative` runs as plain Python in
    its general form, the one with the force actuator's input u (`vehicle.car_general`'s
    kernels; with u = 0 it is the nominal form to the bit, tests/test_car_plant.py). The
    function `vehicle.linear.read_linear` reads the linear model off.
    """
    nc, nd = g.n_corners, g.n_dof
    _, derivative = _reference(nc, nd, True)
    inv_m_body, inv_m_w = g.inv_m_body[:, None], g.inv_m_w[:, None]
    k_t, c_t = g.k_t[:, None], g.c_t[:, None]

    def col(x):
        return np.asarray(x, dtype=np.float64).reshape(nc, 1)

    def f(s, K, C, f_r, u):
        out = np.empty((2 * (nc + nd), 1))
        derivative(np.asarray(s, dtype=np.float64).reshape(-1, 1), col(K), col(C), col(f_r),
                   g.T, inv_m_body, inv_m_w, k_t, c_t, g.k_arb, np.empty((3, nc, 1)), out,
                   None, col(u), False)
        return out[:, 0]

    return f


OUTPUT_ROWS = ("deflection", "suspension_force", "actuator_force", "actuator_power",
               "tyre_force", "v_corner", "a_corner")
"""Rows of `signals`' per-corner result."""


def signals(state: np.ndarray, c_a: np.ndarray, k_a: np.ndarray, x_r: np.ndarray,
            v_r: np.ndarray | None, g: Geometry, seat: np.ndarray
            ) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every signal of one instant, by one pass of the compiled `derivative`.

    Parameters
    ----------
    state (n, S); c_a, k_a (n, C) [N·s/m, N/m]; x_r, v_r (n, C) road height [m] and velocity
    [m/s] under each corner (v_r None: zero); g; seat (D,) the seat's displacement per body
    DOF.

    Returns
    -------
    ({name: (n, C)} per corner, `OUTPUT_ROWS`: deflection d [m], suspension force on the body
    F [N], its controlled part F_a [N], F_a·ḋ [W], dynamic tyre force [N], body-point velocity
    [m/s] and acceleration [m/s²]), body (D + 1, n): q̈ [m/s², rad/s²] and the seat's
    acceleration [m/s²].
    """
    state = kernel_array(state)
    n, nc, nd = state.shape[0], g.n_corners, g.n_dof
    x_r = kernel_array(x_r, (n, nc))
    use_v_r = v_r is not None
    v_r = kernel_array(v_r, (n, nc)) if use_v_r else x_r
    corner = np.empty((len(OUTPUT_ROWS), n, nc))
    body = np.empty((nd + 1, n))
    kernel = _kernels(nc, nd, g.has_arb)[2]
    kernel(state, kernel_array(c_a), kernel_array(k_a), x_r, v_r, use_v_r, g.T, g.inv_m_body,
           g.k_s, g.c_s, g.inv_m_w, g.k_t, g.c_t, g.k_arb, kernel_array(seat), corner, body)
    return dict(zip(OUTPUT_ROWS, corner, strict=True)), body


def corner_signals(state: np.ndarray, g: Geometry) -> tuple[np.ndarray, ...]:
    """Body point z_c, its velocity, wheel z_w and ż_w per corner, each (n, C)."""
    nd, nc = g.n_dof, g.n_corners
    q, z_w = state[:, :nd], state[:, nd:nd + nc]
    q_dot, z_w_dot = state[:, nd + nc:2 * nd + nc], state[:, 2 * nd + nc:]
    return q @ g.T.T, q_dot @ g.T.T, z_w, z_w_dot
