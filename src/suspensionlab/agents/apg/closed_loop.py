"""The quarter car's linear equations and RK4 step maps for the APG adjoint: `CarMatrices`.

With (K, C) held, the quarter car is affine in the state, ṡ = A(K, C)·s + b·f_r with
f_r = k_w·x_r, and A is affine in K and C. Its matrices are the one linear model of the
vehicle, `vehicle.linear.linear_plant` (read off `vehicle.quarter_car.derivative`). One RK4
step of length h is then exactly the matrix map

    s' = M·s + g·f_r,   M = I + hA·P,   g = h·P·b,   P = I + hA/2·(I + hA/3·(I + hA/4))

(RK4 applied to a linear system with a held input). M, g and the rows that give ẍ_b are
polynomials of degree <= 4 in the total damping C and stiffness K (`StepMaps`), expanded
here once: the adjoint evaluates every car's step with one matrix product of the settings'
monomials (`monomials`) and reads ∂/∂C, ∂/∂K off the derivative polynomials with another.
The closed loop itself, in torch for any vehicle, is `rollout.differentiable`; the adjoint
is pinned to it (tests/test_apg.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ...common.validation import InputError
from ...vehicle.linear import linear_plant
from ...vehicle.params import QuarterCarParams
from ...vehicle.quarter_car import internal_steps

DEGREE = 4
"""Degree of the RK4 step map M(K, C) in the settings."""
MONOMIALS = tuple((a, d - a) for d in range(DEGREE + 1) for a in range(d, -1, -1))
"""(i, j) of the monomials γ^i·κ^j (γ = C/C_s, κ = K/K_s), by degree (the first
`N_LOW`: degree < `DEGREE`)."""
N_LOW = sum(1 for a, b in MONOMIALS if a + b < DEGREE)
"""Monomials of degree < `DEGREE` (those of the derivative polynomials)."""
F_MG, F_UWA = slice(0, 20), slice(20, 32)
"""Columns of a step's F: [M | g] (4×5, row-major), then the rows u, w, A₂ (3×4)."""


@dataclass(frozen=True)
class StepMaps:
    """One control step's maps as polynomials in γ = C/C_s, κ = K/K_s.

    With A(K, C) = A₀ + K·E_K + C·E_C and X = h·A, one RK4 step is s' = M·s + g·f_r with
    M = I + X·P, g = h·P·b, P = I + X/2·(I + X/3·(I + X/4)); the true-time ẍ_b between
    s_j and s_{j+1} is u·s_j + w·s_{j+1} with u, w = A₂/2 ± h/8·(A·A)₂ (row 2: ẋ_b's), and
    the seed-sampled one A₂·s. Each is Σ_m coef_m·γ^i·κ^j over `MONOMIALS`.
    """

    coef: np.ndarray
    """(15, 32): F = monomials @ coef, columns `F_MG`, `F_UWA`."""
    dcoef: np.ndarray
    """(10, 64): [∂F/∂γ | ∂F/∂κ] = monomials[:, :N_LOW] @ dcoef."""
    C_s: float
    """Damping scale [N·s/m] (the passive c_b, or 1 when it is 0)."""
    K_s: float
    """Stiffness scale [N/m] (the passive k_b)."""


def _mul(P: dict, Q: dict) -> dict:
    """Product of two matrix polynomials {(i, j): coefficient}."""
    out: dict = {}
    for (a, b), p in P.items():
        for (c, d), q in Q.items():
            out[(a + c, b + d)] = out.get((a + c, b + d), 0.0) + p @ q
    return out


def _plus_identity(P: dict, scale: float) -> dict:
    """I + scale·P."""
    out = {k: scale * v for k, v in P.items()}
    out[(0, 0)] = np.eye(4) + out.get((0, 0), 0.0)
    return out


def step_maps(p: QuarterCarParams, h: float, A0: np.ndarray, EK: np.ndarray,
              EC: np.ndarray, b: np.ndarray) -> StepMaps:
    """`StepMaps` of the car's matrices: the RK4 step's Horner form expanded in γ and κ."""
    C_s, K_s = (float(p.c_b) if p.c_b > 0 else 1.0), float(p.k_b)
    X = {(0, 0): h * A0, (1, 0): h * C_s * EC, (0, 1): h * K_s * EK}
    P = _plus_identity(_mul(X, _plus_identity(_mul(X, _plus_identity(X, 0.25)), 1 / 3)), 0.5)
    M = _plus_identity(_mul(X, P), 1.0)
    A2 = {key: v[2:3] / h for key, v in X.items()}                   # (1, 4) rows
    A2A = _mul(A2, {key: v / h for key, v in X.items()})
    q = h / 8.0
    index = {m: i for i, m in enumerate(MONOMIALS)}
    coef = np.zeros((len(MONOMIALS), 32))
    zero_row, zero = np.zeros((1, 4)), np.zeros((4, 4))
    for key, i in index.items():
        a2, a2a = A2.get(key, zero_row)[0], A2A.get(key, zero_row)[0]
        g = h * (P.get(key, zero) @ b)
        coef[i, F_MG] = np.hstack([M.get(key, zero), g[:, None]]).ravel()
        coef[i, F_UWA] = np.concatenate([0.5 * a2 + q * a2a, 0.5 * a2 - q * a2a, a2])
    dcoef = np.zeros((N_LOW, 64))
    for (a, c), i in index.items():
        if a:
            dcoef[index[(a - 1, c)], :32] += a * coef[i]
        if c:
            dcoef[index[(a, c - 1)], 32:] += c * coef[i]
    return StepMaps(coef, dcoef, C_s, K_s)


_EXP = np.array(MONOMIALS, dtype=np.float64).T          # (2, 15) exponents of γ, κ


def monomials(gamma: np.ndarray, kappa: np.ndarray, out: np.ndarray | None = None
              ) -> np.ndarray:
    """(n, 15): γ^i·κ^j of each car over `MONOMIALS`."""
    return np.multiply(np.power(gamma[:, None], _EXP[0]), np.power(kappa[:, None], _EXP[1]),
                       out=out)


@dataclass(frozen=True)
class CarMatrices:
    """The quarter car's linear equations ṡ = (A₀ + K·E_K + C·E_C)·s + b·f_r
    (`vehicle.linear.linear_plant`, float64 torch tensors) and its integration grid."""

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
    maps: StepMaps
    """One RK4 step's maps as polynomials in the settings (what the adjoint evaluates)."""

    @classmethod
    def of(cls, params: QuarterCarParams, dt: float) -> CarMatrices:
        """The matrices of `linear_plant(params)`, for the plant the adjoint can take: the
        linear one (every nonlinear term off) with no tyre damping (the road held)."""
        p = params
        if p.nonlinear.active:
            raise InputError(f"nonlinear = {p.nonlinear}: the differentiable closed loop "
                             "needs the linear plant (every nonlinear term off)")
        if p.c_w != 0:
            raise InputError(f"c_w = {p.c_w}: the differentiable closed loop holds the road "
                             "height over a step and has no tyre damping term (c_w = 0)")
        plant = linear_plant(p)
        if plant.B_road[2, 0] != 0:
            raise InputError("the road force must not act on the body directly (b₂ = 0)")
        n_int = internal_steps(dt, 1)
        h = dt / n_int
        mats = (plant.A0, plant.AK[0], plant.AC[0], plant.B_road[:, 0])
        as_t = lambda a: torch.tensor(a, dtype=torch.float64)  # noqa: E731
        return cls(p, float(dt), n_int, h, *(as_t(m) for m in mats), step_maps(p, h, *mats))
