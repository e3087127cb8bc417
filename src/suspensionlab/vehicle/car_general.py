"""The car's general kernels: per-car parameters, the nonlinear terms and the force actuator.

`vehicle.car`'s nominal kernels read one parameter set for the whole batch and the
linear (c_a, k_a) law. This module compiles the same equations (`car.make_equations`
with ``general=True``) for the plant features of the realism issue, each off by default:

- parameters per car (the envs' parameter spread, `vehicle.spread`): rows of a table
  (`Rows`, `rows`), one shared by the batch or one per car;
- the nonlinear terms per corner (`vehicle.nonlinear`: unilateral tyre, bump stops,
  progressive spring, asymmetric damper), one `nonlinear.KERNEL_COLUMNS` row per corner
  with that corner's passive damping and static tyre load;
- the fully active force actuator per corner, u_c [N] on the body at corner c (−u_c on
  its wheel), in parallel with the passive spring and damper.

Accuracy across the kinks: event cuts, as the quarter car's (`quarter_car.rk4_events`).
Each internal RK4 step of each car is cut at the secant estimate of the first zero of
its switching functions (per corner W + T, d − gap, d + gap and ḋ for an asymmetric
damper), up to `quarter_car.MAX_SPLITS` times. The cars of a block (`car.LANES`) step
together with a step length per car: a car without a kink in its remaining step takes
a step of length 0 (its state unchanged) while the others are cut, so the block stays
structure-of-arrays. tests/test_car_plant.py checks it against ``solve_ivp`` with events.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

from .car import LANES, Geometry, make_equations
from .jit_cache import kernel_array, read_only, stable_uuids
from .quarter_car import (
    MAX_SPLITS,
    PARALLEL_MIN_ENVS,
    SPLIT_TOL,
    Rows,
    internal_steps,
    suspension_extra_nb,
    suspension_force_nb,
    tyre_contact_nb,
)
from .threads import pick_kernel

NO_FORCE = np.empty((0, 0))
"""``u`` of the general kernels without a force actuator."""


def param_columns(nd: int, nc: int) -> tuple[str, ...]:
    """Columns of `Rows.p` for a car of nd body DOFs and nc corners."""
    return (*(f"inv_m_body{d}" for d in range(nd)), *(f"inv_m_w{c}" for c in range(nc)),
            *(f"k_s{c}" for c in range(nc)), *(f"c_s{c}" for c in range(nc)),
            *(f"k_t{c}" for c in range(nc)), *(f"c_t{c}" for c in range(nc)))


def _row(params) -> tuple[np.ndarray, np.ndarray]:
    g = params.geometry()
    p = np.concatenate([g.inv_m_body, g.inv_m_w, g.k_s, g.c_s, g.k_t, g.c_t])
    nl = params.nonlinear
    loads = np.broadcast_to(params.static_tyre_load, (g.n_corners,))
    return p, np.stack([nl.kernel_row(c_s, w) for c_s, w in zip(g.c_s, loads, strict=True)])


@functools.lru_cache(maxsize=64)
def _rows_of(params) -> Rows:
    return rows([params])


def rows(params) -> Rows:
    """`Rows` of one car's parameters (one shared row, cached) or of one set per car:
    p (r, D + 5C) in `param_columns` order, nl (r, C, 8) (`nonlinear.KERNEL_COLUMNS`) or
    (r, C, 0) if every term is off."""
    if not isinstance(params, (list, tuple)):
        return _rows_of(params)
    made = [_row(q) for q in params]
    p = np.stack([m[0] for m in made])
    if any(q.nonlinear.active for q in params):
        nl = np.stack([m[1] for m in made])
    else:
        nl = np.empty((len(made), made[0][1].shape[0], 0))
    p.setflags(write=False)
    nl.setflags(write=False)
    return Rows(p, nl)


@functools.cache
def _kernels(nc: int, nd: int, arb: bool):
    """The general step kernels (serial, threaded) and outputs kernel of one shape."""
    # Compiled as separate functions (numba's IR inlining of the event-cut RK4 took
    # minutes to compile); LLVM still inlines across them.
    _, derivative_nb = make_equations(suspension_force_nb, nc, nd, numba.njit(cache=True), arb,
                                      general=True, extra=suspension_extra_nb,
                                      contact=tyre_contact_nb)
    S = 2 * (nc + nd)
    W0, V0, U0 = nd, nd + nc, 2 * nd + nc
    G = 4 * nc                                   # switching functions per car

    @numba.njit(cache=True)
    def load(state, c_a, k_a, u, P, NL, i0, nb, s, K, C, mb, mw, kt, ct, nlb, ub):
        """Cars i0 … i0 + nb − 1 and their parameter rows into a block; idle lanes at rest
        with car i0's parameters and no actuator."""
        shared = P.shape[0] == 1
        force_on = u.shape[0] > 0
        for b in range(LANES):
            live = b < nb
            i = np.int64(i0 + b) if live else np.int64(i0)
            r = np.int64(0) if shared else i
            for d in range(nd):
                mb[d, b] = P[r, d]
            for c in range(nc):
                mw[c, b] = P[r, nd + c]
                K[c, b] = P[r, nd + nc + c]
                C[c, b] = P[r, nd + 2 * nc + c]
                kt[c, b] = P[r, nd + 3 * nc + c]
                ct[c, b] = P[r, nd + 4 * nc + c]
                ub[c, b] = 0.0
                if live:
                    K[c, b] += k_a[i, c]
                    C[c, b] += c_a[i, c]
                    if force_on:
                        ub[c, b] = u[i, c]
                for q in range(nlb.shape[2]):
                    nlb[c, b, q] = NL[r, c, q]
            for j in range(S):
                s[j, b] = state[i, j] if live else 0.0

    @numba.njit(cache=True)
    def rk4(s, hv, K, C, f_r, T, mb, mw, kt, ct, k_arb, nlb, ub, nonlin, k1, k2, k3, k4, tmp,
            scratch):
        """One classical RK4 step of length hv[b] for car b of the block, in place on s
        (hv[b] = 0 leaves car b as it is)."""
        derivative_nb(s, K, C, f_r, T, mb, mw, kt, ct, k_arb, scratch, k1, nlb, ub, nonlin)
        for r in range(S):
            for b in range(LANES):
                tmp[r, b] = s[r, b] + 0.5 * hv[b] * k1[r, b]
        derivative_nb(tmp, K, C, f_r, T, mb, mw, kt, ct, k_arb, scratch, k2, nlb, ub, nonlin)
        for r in range(S):
            for b in range(LANES):
                tmp[r, b] = s[r, b] + 0.5 * hv[b] * k2[r, b]
        derivative_nb(tmp, K, C, f_r, T, mb, mw, kt, ct, k_arb, scratch, k3, nlb, ub, nonlin)
        for r in range(S):
            for b in range(LANES):
                tmp[r, b] = s[r, b] + hv[b] * k3[r, b]
        derivative_nb(tmp, K, C, f_r, T, mb, mw, kt, ct, k_arb, scratch, k4, nlb, ub, nonlin)
        for r in range(S):
            for b in range(LANES):
                s[r, b] = s[r, b] + hv[b] / 6.0 * (k1[r, b] + 2.0 * k2[r, b] + 2.0 * k3[r, b]
                                                   + k4[r, b])

    @numba.njit(cache=True)
    def switches(s, f_r, T, kt, ct, nlb, g):
        """The switching functions of every corner into g (4C, LANES): W + T, d − gap,
        d + gap, ḋ (times 0 for a symmetric damper), as the quarter car's `switches`."""
        for b in range(LANES):
            for c in range(nc):
                z = -s[W0 + c, b]
                v = -s[U0 + c, b]
                for d in range(nd):
                    z += T[c, d] * s[d, b]
                    v += T[c, d] * s[V0 + d, b]
                t = f_r[c, b] - kt[c, b] * s[W0 + c, b] - ct[c, b] * s[U0 + c, b]
                g[4 * c, b] = t + nlb[c, b, 6]
                g[4 * c + 1, b] = z - nlb[c, b, 1]
                g[4 * c + 2, b] = z + nlb[c, b, 1]
                g[4 * c + 3, b] = v * nlb[c, b, 7]

    @numba.njit(cache=True)
    def crossing(g0, g1, b):
        """Fraction of car b's step at the secant estimate of its first sign change, 1 if
        none."""
        theta = 1.0
        for j in range(G):
            a = g0[j, b]
            e = g1[j, b]
            if (a > 0.0 and e < 0.0) or (a < 0.0 and e > 0.0):
                th = a / (a - e)
                if th < theta:
                    theta = th
        return theta

    @numba.njit(cache=True)
    def rk4_events(s, h, K, C, f_r, T, mb, mw, kt, ct, k_arb, nlb, ub, k1, k2, k3, k4, tmp,
                   scratch, s1, left, hv, g0, g1):
        """One internal step of length h of every car of the block, each cut at the kinks
        it crosses (`quarter_car.rk4_events`, per car)."""
        for b in range(LANES):
            left[b] = h
        switches(s, f_r, T, kt, ct, nlb, g0)
        for _ in range(MAX_SPLITS):
            s1[:, :] = s
            rk4(s1, left, K, C, f_r, T, mb, mw, kt, ct, k_arb, nlb, ub, True, k1, k2, k3, k4,
                tmp, scratch)
            switches(s1, f_r, T, kt, ct, nlb, g1)
            cut = False
            for b in range(LANES):
                theta = crossing(g0, g1, b)
                if theta >= 1.0 or theta * left[b] <= SPLIT_TOL * h:
                    hv[b] = 0.0                   # no kink left in its step: take it
                    left[b] = 0.0
                    for r in range(S):
                        s[r, b] = s1[r, b]
                else:
                    hv[b] = theta * left[b]
                    cut = True
            if not cut:
                return
            rk4(s, hv, K, C, f_r, T, mb, mw, kt, ct, k_arb, nlb, ub, True, k1, k2, k3, k4,
                tmp, scratch)
            for b in range(LANES):
                left[b] -= hv[b]
            switches(s, f_r, T, kt, ct, nlb, g0)
        rk4(s, left, K, C, f_r, T, mb, mw, kt, ct, k_arb, nlb, ub, True, k1, k2, k3, k4, tmp,
            scratch)

    def make_step(parallel: bool):
        rng = numba.prange if parallel else range

        @numba.njit(parallel=parallel, cache=True)
        def kernel(state, c_a, k_a, u, x_r, v_r, use_v_r, T, P, NL, k_arb, dt, n_int, out,
                   dense):
            n = state.shape[0]
            m = x_r.shape[2]
            h = dt / m / n_int
            want = dense.shape[2] > 0
            nonlin = NL.shape[2] > 0
            for blk in rng((n + LANES - 1) // LANES):
                i0 = blk * LANES
                nb = min(LANES, n - i0)
                K = np.empty((nc, LANES))
                C = np.empty((nc, LANES))
                mb = np.empty((nd, LANES))
                mw = np.empty((nc, LANES))
                kt = np.empty((nc, LANES))
                ct = np.empty((nc, LANES))
                ub = np.empty((nc, LANES))
                nlb = np.empty((nc, LANES, NL.shape[2]))
                f_r = np.zeros((nc, LANES))
                s = np.empty((S, LANES))
                s0 = np.empty((S, LANES))
                s1 = np.empty((S, LANES))
                k1 = np.empty((S, LANES))
                k2 = np.empty((S, LANES))
                k3 = np.empty((S, LANES))
                k4 = np.empty((S, LANES))
                tmp = np.empty((S, LANES))
                scratch = np.empty((3, nc, LANES))
                hv = np.full(LANES, h)
                left = np.empty(LANES)
                g0 = np.empty((G, LANES))
                g1 = np.empty((G, LANES))
                load(state, c_a, k_a, u, P, NL, i0, nb, s, K, C, mb, mw, kt, ct, nlb, ub)
                q = 0
                for j in range(m):
                    for c in range(nc):              # road force held over the sub-step
                        for b in range(nb):
                            f_r[c, b] = kt[c, b] * x_r[i0 + b, c, j]
                        if use_v_r:
                            for b in range(nb):
                                f_r[c, b] += ct[c, b] * v_r[i0 + b, c, j]
                    for _ in range(n_int):
                        if want:
                            s0[:, :] = s
                        if nonlin:
                            rk4_events(s, h, K, C, f_r, T, mb, mw, kt, ct, k_arb, nlb, ub, k1,
                                       k2, k3, k4, tmp, scratch, s1, left, hv, g0, g1)
                        else:
                            rk4(s, hv, K, C, f_r, T, mb, mw, kt, ct, k_arb, nlb, ub, False, k1,
                                k2, k3, k4, tmp, scratch)
                        if want:                   # ṡ at the step's Hermite midpoint
                            derivative_nb(s0, K, C, f_r, T, mb, mw, kt, ct, k_arb, scratch,
                                          k1, nlb, ub, nonlin)
                            derivative_nb(s, K, C, f_r, T, mb, mw, kt, ct, k_arb, scratch, k2,
                                          nlb, ub, nonlin)
                            for r in range(S):
                                for b in range(LANES):
                                    tmp[r, b] = (0.5 * (s0[r, b] + s[r, b])
                                                 + 0.125 * h * (k1[r, b] - k2[r, b]))
                            derivative_nb(tmp, K, C, f_r, T, mb, mw, kt, ct, k_arb, scratch,
                                          k2, nlb, ub, nonlin)
                            for d in range(nd):
                                for b in range(nb):
                                    dense[i0 + b, d, q] = k2[V0 + d, b]
                            q += 1
                for b in range(nb):
                    for r in range(S):
                        out[i0 + b, r] = s[r, b]

        return kernel

    @numba.njit(cache=True)
    def outputs(state, c_a, k_a, u, x_r, v_r, use_v_r, T, P, NL, k_arb, seat, corner, body):
        """`car.signals`' kernel in the general form, corner (9, n, C): its seven rows,
        then 1.0/0.0 flags of the wheel off the road and a bump stop engaged."""
        n = state.shape[0]
        nonlin = NL.shape[2] > 0
        force_on = u.shape[0] > 0
        K = np.empty((nc, LANES))
        C = np.empty((nc, LANES))
        mb = np.empty((nd, LANES))
        mw = np.empty((nc, LANES))
        kt = np.empty((nc, LANES))
        ct = np.empty((nc, LANES))
        ub = np.empty((nc, LANES))
        nlb = np.empty((nc, LANES, NL.shape[2]))
        f_r = np.zeros((nc, LANES))
        s = np.empty((S, LANES))
        ds = np.empty((S, LANES))
        scratch = np.empty((3, nc, LANES))
        for blk in range((n + LANES - 1) // LANES):
            i0 = blk * LANES
            nb = min(LANES, n - i0)
            load(state, c_a, k_a, u, P, NL, i0, nb, s, K, C, mb, mw, kt, ct, nlb, ub)
            derivative_nb(s, K, C, f_r, T, mb, mw, kt, ct, k_arb, scratch, ds, nlb, ub, nonlin)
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
                    f_a = ub[c, b] if force_on else suspension_force_nb(dfl, dfl_dot, k_a[i, c],
                                                                        c_a[i, c])
                    v_c = 0.0
                    a_c = 0.0
                    for d in range(nd):
                        v_c += T[c, d] * s[V0 + d, b]
                        a_c += T[c, d] * ds[V0 + d, b]
                    v_rel = (v_r[i, c] if use_v_r else 0.0) - s[U0 + c, b]
                    t = kt[c, b] * (x_r[i, c] - s[W0 + c, b]) + ct[c, b] * v_rel
                    lift = 0.0
                    stop = 0.0
                    if nonlin:
                        lift = 1.0 if t + nlb[c, b, 6] < 0.0 else 0.0
                        stop = 1.0 if abs(dfl) > nlb[c, b, 1] else 0.0
                        t = tyre_contact_nb(t, nlb[c, b])
                    corner[0, i, c] = dfl
                    corner[1, i, c] = scratch[0, c, b]
                    corner[2, i, c] = f_a
                    corner[3, i, c] = f_a * dfl_dot
                    corner[4, i, c] = t
                    corner[5, i, c] = v_c
                    corner[6, i, c] = a_c
                    corner[7, i, c] = lift
                    corner[8, i, c] = stop

    return stable_uuids(make_step(False), make_step(True), outputs)  # cacheable closures


def _table(table: Rows, n: int) -> Rows:
    if table.p.shape[0] not in (1, n) or table.nl.shape[0] != table.p.shape[0]:
        raise ValueError(f"parameter rows {table.p.shape[0]} (nonlinear {table.nl.shape[0]}): "
                         f"must be 1 or the batch's {n}")
    return table


def _force(u: np.ndarray | None, n: int, nc: int) -> np.ndarray:
    if u is None:
        return NO_FORCE
    return kernel_array(u, (n, nc))


def step(state: np.ndarray, c_a: np.ndarray, k_a: np.ndarray, u: np.ndarray | None,
         x_r: np.ndarray, v_r: np.ndarray | None, g: Geometry, table: Rows, dt: float,
         dense: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """`car.step` in the general form: parameters from `table` (`rows`), u (n, C) [N] a
    force actuator's force per corner (None: none; c_a = k_a = 0 with it), the nonlinear
    terms if the table has them. g gives the corner geometry T and the anti-roll bars."""
    state = kernel_array(state)
    n = state.shape[0]
    nc = g.n_corners
    x_r = kernel_array(x_r)
    use_v_r = v_r is not None
    v_r = kernel_array(v_r) if use_v_r else x_r
    if x_r.ndim != 3 or x_r.shape[:2] != (n, nc) or v_r.shape != x_r.shape:
        raise ValueError(f"x_r has shape {x_r.shape}: must be ({n}, {nc}, m)")
    table = _table(table, n)
    out = np.empty_like(state)
    m = x_r.shape[2]
    n_int = internal_steps(dt, m)
    acc = np.empty((n, g.n_dof, m * n_int if dense else 0))
    serial, parallel, _ = _kernels(nc, g.n_dof, g.has_arb)
    kernel = pick_kernel(n, serial, parallel, PARALLEL_MIN_ENVS, work=m)
    kernel(state, _setting(c_a, n, nc), _setting(k_a, n, nc), _force(u, n, nc), x_r, v_r,
           use_v_r, g.T, read_only(table.p), read_only(table.nl), g.k_arb, float(dt), n_int,
           out, acc)
    return (out, acc) if dense else out


def _setting(x, n: int, nc: int) -> np.ndarray:
    return kernel_array(x, (n, nc))


OUTPUT_ROWS = ("deflection", "suspension_force", "actuator_force", "actuator_power",
               "tyre_force", "v_corner", "a_corner", "lift_off", "bump_stop")
"""Rows of `signals`' per-corner result (`car.OUTPUT_ROWS` and two flags)."""


def signals(state: np.ndarray, c_a: np.ndarray, k_a: np.ndarray, u: np.ndarray | None,
            x_r: np.ndarray, v_r: np.ndarray | None, g: Geometry, table: Rows,
            seat: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """`car.signals` in the general form (`step`'s arguments), with "lift_off" (1.0 while
    the wheel is off the road: the tyre would have to pull) and "bump_stop" (1.0 while
    |d| > gap) per corner; F_a is u with the force actuator. The tyre force is the
    unilateral one (never below −W) with the unilateral tyre."""
    state = kernel_array(state)
    n, nc, nd = state.shape[0], g.n_corners, g.n_dof
    x_r = kernel_array(x_r, (n, nc))
    use_v_r = v_r is not None
    v_r = kernel_array(v_r, (n, nc)) if use_v_r else x_r
    table = _table(table, n)
    corner = np.empty((len(OUTPUT_ROWS), n, nc))
    body = np.empty((nd + 1, n))
    kernel = _kernels(nc, nd, g.has_arb)[2]
    kernel(state, _setting(c_a, n, nc), _setting(k_a, n, nc), _force(u, n, nc), x_r, v_r,
           use_v_r, g.T, read_only(table.p), read_only(table.nl), g.k_arb,
           kernel_array(seat), corner, body)
    return dict(zip(OUTPUT_ROWS, corner, strict=True)), body


@functools.cache
def _reference(nc: int, nd: int):
    """The general `make_equations` in plain Python (numpy arrays)."""
    from .nonlinear import suspension_extra, tyre_contact
    from .quarter_car import suspension_force_term
    return make_equations(suspension_force_term, nc, nd, general=True, extra=suspension_extra,
                          contact=tyre_contact)


def derivatives(state: np.ndarray, c_a: np.ndarray, k_a: np.ndarray, x_r: np.ndarray,
                g: Geometry, params, v_r: np.ndarray | float = 0.0,
                u: np.ndarray | float = 0.0) -> np.ndarray:
    """ṡ of one car (S,) with its nonlinear terms (``params.nonlinear``) and a force u per
    corner [N], by the general `derivative` run as plain Python: the reference for
    solve_ivp. `params` gives the nonlinear rows and the static loads."""
    s = np.asarray(state, dtype=np.float64)
    nc, nd = g.n_corners, g.n_dof

    def col(x):                                  # a per-corner value as a (C, 1) block
        return np.broadcast_to(np.asarray(x, dtype=np.float64), (nc,)).reshape(nc, 1)

    table = rows(params)
    nl = table.nl[0][:, None, :] if table.nl.shape[2] else None
    out = np.empty((s.shape[0], 1))
    _, derivative = _reference(nc, nd)
    derivative(s.reshape(-1, 1), col(g.k_s) + col(k_a), col(g.c_s) + col(c_a),
               col(g.k_t) * col(x_r) + col(g.c_t) * col(v_r), g.T, g.inv_m_body[:, None],
               col(g.inv_m_w), col(g.k_t), col(g.c_t), g.k_arb, np.empty((3, nc, 1)), out,
               nl, col(u), nl is not None)
    return out[:, 0]


def is_nominal(params, force_max: float | None, table: Rows | None) -> bool:
    """True if `car`'s nominal kernels cover the run: the model's own parameters, no
    nonlinear term and no force actuator."""
    return table is None and force_max is None and not params.nonlinear.active


__all__ = ["OUTPUT_ROWS", "derivatives", "is_nominal", "param_columns", "rows", "signals",
           "step"]
