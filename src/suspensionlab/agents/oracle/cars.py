"""The road-aware optimum's plant for the half and full car, read off `vehicle.car`'s equations.

`car_plant` is the car's linear model (`vehicle.linear.linear_plant`, read off its one
`derivative` in `vehicle.car`: the function its kernels are built from) as a
`linear.LinearPlant`; `car_inputs` turns the heights under each corner
(`rollout.engine.sample_roads`: the rear wheels see the front's profile L/v later) into
the road force on each wheel per sub-step, exactly as the rollout does (k_t·x_r +
c_t·ẋ_r, ẋ_r the forward difference over the sub-step), and the car's own
`initial_state`.

Objectives on a car, the columns the evaluation reports for it: ``v_b`` is mean |ż| (the
body's heave velocity at the centre of gravity, `mean_abs_v_b` of a car record) and
``a_b`` the true-time mean |z̈| (`mean_abs_a_b`); both equal the seat's when the seat is
at the centre of gravity (x_seat = 0, the presets' default).
"""

from __future__ import annotations

import numpy as np

from ...common.validation import require
from .linear import LinearPlant, plant_of


def car_plant(vehicle) -> LinearPlant:
    """A half or full car (`vehicle.corner_car.CornerCar`) as a `linear.LinearPlant`
    (`linear.plant_of`: read off the car's derivative; outputs ż and z̈)."""
    return plant_of(vehicle)


def car_inputs(vehicle, heights: np.ndarray, dt: float, steps: int, substeps: int
               ) -> tuple[np.ndarray, np.ndarray]:
    """(u, s0): the road force on each wheel (K, T, m, C) [N] and the initial states (K, S).

    heights (K, C, >= T·m + 1) [m] at the sub-step grid, as `sample_roads` gives them.
    """
    g = vehicle.geometry
    heights = np.asarray(heights, dtype=np.float64)
    K, T, m = heights.shape[0], int(steps), int(substeps)
    require(heights.ndim == 3 and heights.shape[1] == g.n_corners
            and heights.shape[2] >= T * m + 1, "heights", heights.shape,
            f"(K, {g.n_corners}, >= steps·substeps + 1 = {T * m + 1})")
    x = heights[:, :, :T * m]
    u = g.k_t[None, :, None] * x
    if np.any(g.c_t > 0):
        u = u + g.c_t[None, :, None] * (np.diff(heights[:, :, :T * m + 1], axis=2) / (dt / m))
    u = np.moveaxis(u.reshape(K, g.n_corners, T, m), 1, 3)
    return np.ascontiguousarray(u), vehicle.initial_state(heights[:, :, 0])
