"""The quarter car's linear equations for the APG trainer's adjoint (`adjoint`): `CarMatrices`.

With (K, C) held, the quarter car is affine in the state, ṡ = A(K, C)·s + b·f_r with
f_r = k_w·x_r, and A is affine in K and C. Its matrices are the one linear model of the
vehicle, `vehicle.linear.linear_plant` (read off `vehicle.quarter_car.derivative`). One RK4
step of length h is then exactly the matrix map

    s' = M·s + g·f_r,   M = I + hA·P,   g = h·P·b,   P = I + hA/2·(I + hA/3·(I + hA/4))

(RK4 applied to a linear system with a held input), which the adjoint differentiates by
hand. The closed loop itself, in torch for any vehicle, is `rollout.differentiable`; the
adjoint is pinned to it (tests/test_apg.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from ...common.validation import InputError
from ...vehicle.linear import linear_plant
from ...vehicle.params import QuarterCarParams
from ...vehicle.quarter_car import internal_steps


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
        as_t = lambda a: torch.tensor(a, dtype=torch.float64)  # noqa: E731
        return cls(p, float(dt), n_int, dt / n_int, as_t(plant.A0), as_t(plant.AK[0]),
                   as_t(plant.AC[0]), as_t(plant.B_road[:, 0]))
