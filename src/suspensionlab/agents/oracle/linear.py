"""Any vehicle of the lab as a linear plant: its RK4 as one matrix per step, and the adjoint.

For a held setting the equations every vehicle model is written in (the quarter car's
`vehicle.quarter_car.derivative`, the half and full car's `vehicle.car.derivative`) are
affine: ṡ = A(K, C)·s + B·f_r, with A affine in each corner's total stiffness K_c and
damping C_c and f_r the road's force on each wheel. A₀, ∂A/∂K_c, ∂A/∂C_c and B are the
vehicle's linear model, read off that derivative by `vehicle.linear.linear_plant` (the
reader every linear design uses); `plant_of` adds the objective's outputs, so there is
one set of equations.

Classical RK4 of a linear system with the input held is one affine map per internal step
h, exactly (the four stages multiply out):

    s' = P·s + Q·f_r,   X = h·A,  R = I + X/2 + X²/6 + X³/24,  P = I + X·R,  Q = h·R·B.

The maps of a control step are polynomials of degree <= 4 in the setting
(`Expansion`: exact products of the plant's matrices, built once), so `forward` evaluates
them for all steps in one matrix product and the compiled kernel runs the recurrence,
one S×S matrix-vector product per internal step (the vehicle's RK4 kernel evaluates the
derivative four times); it equals that kernel to rounding (tests). The true-time output
y = c·ṡ at the middle of each internal step uses the same cubic Hermite midpoint as the
simulators (`quarter_car.midpoint_a_b`): mid = ½(s + s') + h/8·A·(s − s').

`backward` is the exact discrete adjoint of `forward`: λ ← Pᵀλ per internal step, the
outer products λ'sᵀ, λ'f_rᵀ and the outputs' terms accumulated into ∂L/∂(maps) of each
step, and through the polynomial ∂L/∂K_c, ∂L/∂C_c.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numba
import numpy as np

from ...vehicle.linear import linear_plant, power_of_two_near


@dataclass(frozen=True, eq=False)
class LinearPlant:
    """ṡ = (A0 + Σ_c K_c·AK[c] + C_c·AC[c])·s + B·f_r, and the objective's two outputs."""

    A0: np.ndarray
    """A at K = C = 0 (S, S)."""
    AK: np.ndarray
    """∂A/∂K_c per corner (nc, S, S) [1/(N/m) units of A]."""
    AC: np.ndarray
    """∂A/∂C_c per corner (nc, S, S)."""
    B: np.ndarray
    """Road force on each wheel → ṡ (S, nc)."""
    k_b: np.ndarray
    """Passive stiffness per corner (nc,) [N/m]: K_c = k_b,c + k_a,c."""
    c_b: np.ndarray
    """Passive damping per corner (nc,) [N·s/m]: C_c = c_b,c + c_a,c."""
    velocity: np.ndarray
    """Velocity output v = velocity·s (S,) (ẋ_b, or the seat's heave velocity) [m/s]."""
    acceleration: np.ndarray
    """Acceleration output y = acceleration·ṡ (S,) (ẍ_b, or the seat's) [m/s²]."""

    @property
    def n_states(self) -> int:
        return self.A0.shape[0]

    @property
    def n_corners(self) -> int:
        return self.B.shape[1]


def plant_of(vehicle) -> LinearPlant:
    """The `LinearPlant` of a vehicle (`vehicle.linear.linear_plant`'s reading of its
    derivative), with the heave velocity and acceleration as the objective's outputs.

    vehicle : QuarterCarParams or a vehicle model, as `linear_plant` takes it.
    """
    p = linear_plant(vehicle)
    heave = np.eye(p.n_states)[p.heave]                 # ż in s, z̈ in ṡ
    return LinearPlant(A0=p.A0, AK=p.AK, AC=p.AC, B=p.B_road, k_b=p.k_s, c_b=p.c_s,
                       velocity=heave, acceleration=heave)






@dataclass(frozen=True, eq=False)
class Expansion:
    """P, Q and the output rows as polynomials in the scaled setting, for one step h.

    With κ_v = θ_v/σ_v (θ = (K_0.., C_0..), σ_v a power of two near the passive value)
    every map of a control step is Σ_α κ^α·coef[α] over the monomials α of degree <= 4:
    coef[α] = [P_α (S·S), Q_α (S·nc), a1_α (S), a2_α (S)] with a1 = Aᵀc, a2 = AᵀAᵀc (c the
    acceleration row). Built once per problem from products of the plant's matrices; per
    control step the kernels evaluate the monomials and one small matrix-vector product,
    and the adjoint reads ∂/∂κ_v off the same coefficients.
    """

    plant: LinearPlant
    h: float
    """Internal RK4 step [s]."""
    scale: np.ndarray
    """σ_v (2·nc,)."""
    coef: np.ndarray
    """(n_mono, S·S + S·nc + 2·S)."""
    parent: np.ndarray
    """Monomial i = monomial parent[i] · κ[var[i]] (i >= 1; entry 0 is the constant 1)."""
    var: np.ndarray
    dmono: np.ndarray
    """(2·nc, n_mono, n_mono): ∂κ^α_i/∂κ_v = Σ_j dmono[v, i, j]·κ^α_j (α_v where α_j = α_i
    less one κ_v)."""
    by: np.ndarray
    """c·B (nc,): the road force's direct part of the acceleration output."""


def expand(plant: LinearPlant, h: float) -> Expansion:
    """The `Expansion` of `plant` for the internal step h [s] (exact products, no fit)."""
    from itertools import product

    p = plant
    S, nc = p.n_states, p.n_corners
    nv = 2 * nc
    scale = np.array([power_of_two_near(k) for k in p.k_b] + [power_of_two_near(c) for c in p.c_b])
    E = [p.A0] + [scale[v] * (p.AK[v] if v < nc else p.AC[v - nc]) for v in range(nv)]
    monos = [()]                                       # sorted tuples of variable indices
    for d in range(1, 5):
        monos += [m for m in product(range(nv), repeat=d) if list(m) == sorted(m)]
    index = {m: i for i, m in enumerate(monos)}
    L_c = S * S + S * nc + 2 * S
    coef = np.zeros((len(monos), L_c))
    eye = np.eye(S)
    Pm = np.zeros((len(monos), S, S))
    Rm = np.zeros((len(monos), S, S))
    Pm[0] += eye
    Rm[0] += eye
    a1 = np.zeros((len(monos), S))
    a2 = np.zeros((len(monos), S))
    fact = (1.0, 1.0, 2.0, 6.0, 24.0, 120.0)
    for L in range(1, 5):
        for word in product(range(nv + 1), repeat=L):
            W = eye
            for w in word:
                W = W @ E[w]
            i = index[tuple(sorted(w - 1 for w in word if w > 0))]
            Pm[i] += h ** L * W / fact[L]
            if L <= 3:
                Rm[i] += h ** L * W / fact[L + 1]
            if L == 1:
                a1[i] += W.T @ p.acceleration
            elif L == 2:
                a2[i] += W.T @ p.acceleration
    for i in range(len(monos)):
        coef[i] = np.concatenate([Pm[i].ravel(), (h * Rm[i] @ p.B).ravel(), a1[i], a2[i]])
    parent = np.zeros(len(monos), dtype=np.int64)
    var = np.zeros(len(monos), dtype=np.int64)
    deriv = []
    for i, m in enumerate(monos):
        if m:
            parent[i], var[i] = index[m[:-1]], m[-1]
            for v in sorted(set(m)):
                rest = list(m)
                rest.remove(v)
                deriv.append((i, v, index[tuple(rest)], m.count(v)))
    dmono = np.zeros((nv, len(monos), len(monos)))
    for i, v, j, cnt in deriv:
        dmono[v, i, j] = cnt
    return Expansion(plant=p, h=float(h), scale=scale, coef=coef, parent=parent, var=var,
                     dmono=dmono, by=p.acceleration @ p.B)


def _source(S: int, nc: int) -> str:
    """Python source of the forward and backward kernels for S states and nc corners, the
    step's matrices and vectors unrolled into scalar locals (registers, not arrays): per
    internal step one S×S matrix-vector product forward, and backward one more and the
    outer products accumulated into ∂L/∂(maps) of the control step."""
    rs, cs = range(S), range(nc)
    L = S * S + S * nc + 2 * S
    # Entry e of the flat maps: P (S·S), Q (S·nc), a1 (S), a2 (S), as local names.
    names = ([f"p{r}_{c}" for r in rs for c in rs] + [f"q{r}_{c}" for r in rs for c in cs]
             + [f"a{r}" for r in rs] + [f"b{r}" for r in rs])

    def dot(terms):
        return " + ".join(terms) if terms else "0.0"

    fw = ["def forward(u, start, maps, by, h, n_int, fine, sampled, dense):",
          "    n, T, m, _ = u.shape",
          "    n_sub = m * n_int",
          "    want = dense.shape[2] > 0",
          "    h8 = 0.125 * h",
          *[f"    by{c} = by[{c}]" for c in cs],
          "    for i in range(n):",
          *[f"        s{r} = start[i, {r}]" for r in rs],
          *[f"        fine[i, 0, {r}] = s{r}" for r in rs],
          "        for k in range(T):",
          *[f"            {names[e]} = maps[i, k, {e}]" for e in range(L)],
          f"            sampled[i, k] = {dot([f'a{r} * s{r}' for r in rs])}",
          "            idx = k * n_sub",
          "            for j in range(m):",
          *[f"                u{c} = u[i, k, j, {c}]" for c in cs],
          "                for _ in range(n_int):",
          *[f"                    t{r} = " + dot([f"p{r}_{c} * s{c}" for c in rs]
                                                + [f"q{r}_{c} * u{c}" for c in cs]) for r in rs],
          "                    if want:",
          "                        dense[i, k, idx - k * n_sub] = (0.5 * (" + dot(
              [f"a{r} * (s{r} + t{r})" for r in rs]) + ") + h8 * (" + dot(
              [f"b{r} * (s{r} - t{r})" for r in rs]) + ")" + "".join(
              f" + by{c} * u{c}" for c in cs) + ")",
          *[f"                    s{r} = t{r}" for r in rs],
          "                    idx += 1",
          *[f"                    fine[i, idx, {r}] = s{r}" for r in rs]]
    bw = ["def backward(u, fine, maps, g_states, g_sampled, g_dense, h, n_int, G, grad_s0):",
          "    n, T, m, _ = u.shape",
          "    n_sub = m * n_int",
          "    want = g_dense.shape[2] > 0",
          "    h8 = 0.125 * h",
          "    for i in range(n):",
          *[f"        l{r} = g_states[i, T, {r}]" for r in rs],
          "        for k in range(T - 1, -1, -1):",
          *[f"            {names[e]} = maps[i, k, {e}]" for e in range(S * S)],
          *[f"            {names[e]} = maps[i, k, {e}]" for e in range(S * S + S * nc, L)],
          *[f"            g{names[e]} = 0.0" for e in range(L)],
          "            base = k * n_sub",
          "            for q in range(n_sub - 1, -1, -1):",
          "                j = q // n_int",
          *[f"                u{c} = u[i, k, j, {c}]" for c in cs],
          *[f"                s{r} = fine[i, base + q, {r}]" for r in rs],
          "                gd = g_dense[i, k, q] if want else 0.0",
          "                if gd != 0.0:",
          *[f"                    t{r} = fine[i, base + q + 1, {r}]" for r in rs],
          *[f"                    l{r} += gd * (0.5 * a{r} - h8 * b{r})" for r in rs],
          *[f"                    ga{r} += gd * 0.5 * (s{r} + t{r})" for r in rs],
          *[f"                    gb{r} += gd * h8 * (s{r} - t{r})" for r in rs],
          *[f"                gp{r}_{c} += l{r} * s{c}" for r in rs for c in rs],
          *[f"                gq{r}_{c} += l{r} * u{c}" for r in rs for c in cs],
          *[f"                n{c} = " + dot([f"p{r}_{c} * l{r}" for r in rs])
            + f" + gd * (0.5 * a{c} + h8 * b{c})" for c in rs],
          *[f"                l{r} = n{r}" for r in rs],
          *[f"            l{r} += g_states[i, k, {r}]" for r in rs],
          "            gs = g_sampled[i, k]",
          *[f"            ga{r} += gs * fine[i, base, {r}]" for r in rs],
          *[f"            l{r} += gs * a{r}" for r in rs],
          *[f"            G[i, k, {e}] = g{names[e]}" for e in range(L)],
          *[f"        grad_s0[i, {r}] = l{r}" for r in rs]]
    return "\n".join(fw + [""] + bw) + "\n"


@functools.cache
def _kernels(S: int, nc: int):
    """(forward, backward) compiled for S states and nc corners (`_source`; numba compiles
    them once per process and size)."""
    ns = {"np": np}
    exec(compile(_source(S, nc), f"<oracle kernels S={S} nc={nc}>", "exec"), ns)  # noqa: S102
    return numba.njit(ns["forward"]), numba.njit(ns["backward"])


def _buffer(buffers: dict | None, name: str, shape: tuple[int, ...]) -> np.ndarray:
    """An uninitialised float64 array of `shape`, kept in `buffers` for the next call (a
    fresh array of megabytes costs its page faults on every evaluation); None: a new one."""
    if buffers is None:
        return np.empty(shape)
    a = buffers.get((name, shape))
    if a is None:
        a = buffers[(name, shape)] = np.empty(shape)
    return a


def _monomials(ex: Expansion, k_a: np.ndarray, c_a: np.ndarray,
               buffers: dict | None = None) -> np.ndarray:
    """κ^α of every control step (n_mono, n·T), κ = (k_b + k_a, c_b + c_a)/σ (monomial-major:
    each product one contiguous pass)."""
    p = ex.plant
    n, T, nc = k_a.shape
    th = _buffer(buffers, "theta", (2 * nc, n * T))
    th[:nc] = ((p.k_b + k_a) / ex.scale[:nc]).reshape(-1, nc).T
    th[nc:] = ((p.c_b + c_a) / ex.scale[nc:]).reshape(-1, nc).T
    mono = _buffer(buffers, "mono", (ex.coef.shape[0], n * T))
    mono[0] = 1.0
    for i in range(1, mono.shape[0]):
        np.multiply(mono[ex.parent[i]], th[ex.var[i]], out=mono[i])
    return mono


def _f64(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One `forward` pass, kept for its `backward`."""

    ex: Expansion
    k_a: np.ndarray
    c_a: np.ndarray
    u: np.ndarray
    n_int: int
    fine: np.ndarray
    """Internal states (n, T·m·n_int + 1, S)."""
    maps: np.ndarray
    sampled: np.ndarray
    """Output at each step's start with its setting (n, T)."""
    dense: np.ndarray
    """Output in true time (n, T, m·n_int), or 0 columns."""
    mono: np.ndarray
    """κ^α per step (n_mono, n·T)."""
    buffers: dict | None = None
    """Arrays reused from call to call (`forward`'s `buffers`), or None."""

    @property
    def states(self) -> np.ndarray:
        """States at the control instants (n, T + 1, S) (a view of `fine`)."""
        return self.fine[:, ::self.u.shape[2] * self.n_int]


def forward(ex: Expansion, k_a: np.ndarray, c_a: np.ndarray, u: np.ndarray, s0: np.ndarray,
            n_int: int, dense: bool = True, buffers: dict | None = None) -> Trajectory:
    """T control steps of the plant: k_a, c_a (n, T, nc) [N/m, N·s/m]; u (n, T, m, nc) the
    road force on each wheel over each of m sub-steps [N]; s0 (n, S); n_int internal RK4
    steps of ``ex.h`` per sub-step. Each step's maps are Σ_α κ^α·coef[α], one matrix
    product for all steps at once; the kernel runs the recurrence.

    `buffers` (a dict, kept by the caller): the arrays of this pass and its `backward` are
    taken from it and left in it, so the next call overwrites this trajectory (an
    optimiser's loop, one trajectory alive at a time)."""
    p = ex.plant
    k_a, c_a, u, s0 = _f64(k_a), _f64(c_a), _f64(u), _f64(s0)
    n, T, m, _ = u.shape
    mono = _monomials(ex, k_a, c_a, buffers)
    maps = _buffer(buffers, "maps", (n * T, ex.coef.shape[1]))
    np.matmul(mono.T, ex.coef, out=maps)
    maps = maps.reshape(n, T, -1)
    fine = _buffer(buffers, "fine", (n, T * m * n_int + 1, p.n_states))
    sampled = _buffer(buffers, "sampled", (n, T))
    d = _buffer(buffers, "dense", (n, T, m * n_int if dense else 0))
    _kernels(p.n_states, p.n_corners)[0](u, s0, maps, ex.by, ex.h, int(n_int), fine, sampled, d)
    return Trajectory(ex, k_a, c_a, u, int(n_int), fine, maps, sampled, d, mono, buffers)


def backward(tr: Trajectory, g_states: np.ndarray | None, g_sampled: np.ndarray | None,
             g_dense: np.ndarray | None, with_s0: bool = False):
    """The exact discrete adjoint of `forward`: (∂L/∂k_a, ∂L/∂c_a), each (n, T, nc), from
    ∂L/∂states (n, T + 1, S), ∂L/∂sampled (n, T) and ∂L/∂dense (None: zero); and
    ∂L/∂s0 (n, S) third if `with_s0`. The kernel gives ∂L/∂(maps) of each step, G; then
    ∂L/∂κ_v = Σ_α (coef[α]·G)·∂κ^α/∂κ_v."""
    ex, p = tr.ex, tr.ex.plant
    n, T, m, nc = tr.u.shape
    g_st = np.zeros((n, T + 1, p.n_states)) if g_states is None else _f64(g_states)
    gs = np.zeros((n, T)) if g_sampled is None else _f64(g_sampled)
    gd = np.empty((n, T, 0)) if g_dense is None else _f64(g_dense)
    b = tr.buffers
    G, g0 = _buffer(b, "G", tr.maps.shape), np.empty((n, p.n_states))
    _kernels(p.n_states, nc)[1](tr.u, tr.fine, tr.maps, g_st, gs, gd, ex.h, tr.n_int, G, g0)
    dots = np.matmul(ex.coef, G.reshape(n * T, -1).T,
                     out=_buffer(b, "dots", (ex.coef.shape[0], n * T)))   # (n_mono, n·T)
    part = _buffer(b, "part", dots.shape)
    gkap = np.stack([np.einsum("jq,jq->q", np.matmul(ex.dmono[v].T, dots, out=part), tr.mono)
                     for v in range(2 * nc)], axis=-1).reshape(n, T, -1) / ex.scale
    gk, gc = gkap[..., :nc], gkap[..., nc:]
    return (gk, gc, g0) if with_s0 else (gk, gc)
