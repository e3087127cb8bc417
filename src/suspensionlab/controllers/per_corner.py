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
from ..vehicle.car import corner_signals
from ..vehicle.params import QuarterCarParams
from .actuator import achievable_force_range, realise_force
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


def corner_motion(state: np.ndarray, vehicle) -> tuple[np.ndarray, np.ndarray]:
    """Each corner's deflection d and its rate ḋ (n, C) from a car's state rows (n, S)."""
    z, z_dot, z_w, z_w_dot = corner_signals(state, vehicle.geometry)
    return z - z_w, z_dot - z_w_dot


def force_boxes(state: np.ndarray, vehicle, corners) -> tuple[np.ndarray, np.ndarray]:
    """(f_lo, f_hi) (n, C) [N]: what each corner's actuator can give at its measured
    deflection and rate (`actuator.achievable_force_range`), or ±F_max on the force actuator."""
    force_max = getattr(vehicle, "force_max", None)
    if force_max is not None:
        hi = np.full((state.shape[0], len(corners)), float(force_max))
        return -hi, hi
    d, d_dot = corner_motion(state, vehicle)
    lo, hi = np.empty_like(d), np.empty_like(d)
    for c, p in enumerate(corners):
        lo[:, c], hi[:, c] = achievable_force_range(d[:, c], d_dot[:, c], p)
    return lo, hi


def realise_corners(f: np.ndarray, state: np.ndarray, vehicle, corners) -> np.ndarray:
    """The car's action for desired corner forces f (n, C) [N]: each corner's bounded
    (k_a, c_a) closest to its force (`actuator.realise_force`), or on the force actuator
    f as it is, clipped to ±F_max."""
    force_max = getattr(vehicle, "force_max", None)
    if force_max is not None:
        return np.clip(f / force_max, -1.0, 1.0)
    d, d_dot = corner_motion(state, vehicle)
    setting = np.empty((f.shape[0], 2 * len(corners)))
    for c, p in enumerate(corners):
        k_a, c_a = realise_force(f[:, c], d[:, c], d_dot[:, c], p)
        setting[:, 2 * c], setting[:, 2 * c + 1] = c_a, k_a
    return vehicle.action(setting)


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
