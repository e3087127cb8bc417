"""The quarter car's linear equations for the APG trainer's adjoint (`adjoint`): `CarMatrices`.

With (K, C) held, `vehicle.quarter_car.derivative` is affine in the state,
ṡ = A(K, C)·s + b·f_r with f_r = k_w·x_r, and A is affine in K and C; its matrices are read
off `derivative` once. One RK4 step of length h is then exactly the matrix map

    s' = M·s + g·f_r,   M = I + hA·P,   g = h·P·b,   P = I + hA/2·(I + hA/3·(I + hA/4))

(RK4 applied to a linear system with a held input), which the adjoint differentiates by
hand. The closed loop itself, in torch for any vehicle, is `rollout.differentiable`; the
adjoint is pinned to it (tests/test_apg.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ...common.validation import InputError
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
