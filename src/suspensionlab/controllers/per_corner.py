"""The classic laws on a car with C corners: one quarter-car law per corner.

Corner c of a vehicle is a quarter car: the sprung mass it carries at rest
(its static tyre load over g, less its wheel), its wheel, spring, damper and
tyre, and its own (c_a, k_a) actuator with the vehicle's bounds
(`corner_params`). `PerCorner` runs one law per corner on that corner's
readings (the per-corner observation sets ``paper`` and ``extended`` hold, block
by block, one column per corner: `rollout.observations`), so the skyhook family
uses each corner's body velocity, as per-corner semi-active control does in a
car. Laws that need the whole state (LQR) have no per-corner form.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..common.validation import InputError
from ..rollout.observations import PER_CORNER_SETS, layout
from ..vehicle.params import QuarterCarParams
from .base import Controller


def corner_params(vehicle, corner: int) -> QuarterCarParams:
    """The quarter car of one corner of `vehicle` (a `VehicleModel` with a ``geometry``)."""
    g, p = vehicle.geometry, vehicle.params
    load = float(np.atleast_1d(vehicle.static_tyre_load)[corner])
    m_w = float(g.m_w[corner])
    return QuarterCarParams(m_b=load / p.g - m_w, m_w=m_w, k_b=float(g.k_s[corner]),
                            c_b=float(g.c_s[corner]), k_w=float(g.k_t[corner]),
                            c_w=float(g.c_t[corner]), k_a_min=p.k_a_min, k_a_max=p.k_a_max,
                            c_a_min=p.c_a_min, c_a_max=p.c_a_max, g=p.g)


class PerCorner:
    """One quarter-car law per corner; actions (n, 2C), corner-major (c_a, k_a) pairs.

    Parameters
    ----------
    make_law : callable QuarterCarParams → Controller
        Builds the law of one corner from that corner's quarter car.
    vehicle : VehicleModel
        A car with corners (`vehicle.corner_car`).
    """

    def __init__(self, make_law: Callable[[QuarterCarParams], Controller], vehicle) -> None:
        self.vehicle = vehicle
        self.laws = [make_law(corner_params(vehicle, c)) for c in range(vehicle.n_corners)]
        self.name = self.laws[0].name
        self.observation = self.laws[0].observation
        if self.observation not in PER_CORNER_SETS:
            raise InputError(f"controller {self.name!r} reads the {self.observation!r} "
                             f"observation: per-corner control needs one of "
                             f"{', '.join(PER_CORNER_SETS)}")
        blocks = layout(self.observation, vehicle.n_states, vehicle.n_corners)
        starts = np.array([b.start for b in blocks.values()])
        # Column of block j for corner c: starts[j] + c.
        self._columns = [starts + c for c in range(vehicle.n_corners)]

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        for law in self.laws:
            law.reset(n, rng)

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        out = np.empty((obs.shape[0], 2 * len(self.laws)))
        for c, (law, cols) in enumerate(zip(self.laws, self._columns, strict=True)):
            out[:, 2 * c:2 * c + 2] = law.act(obs[:, cols])
        return out

    def __repr__(self) -> str:
        return f"PerCorner({self.laws[0]!r} × {len(self.laws)})"
