"""Half car (4 DOF: heave z, pitch θ, front and rear wheel): parameters and presets.

The equations are `vehicle.car`'s with D = 2 body DOFs and C = 2 corners at x = +a
(front) and x = −b (rear) from the centre of gravity, in ISO 8855's axes (x forward, z
up; pitch θ positive nose down, so the front moves by z − a·θ and the rear by z + b·θ).
Each corner is an axle's two wheels lumped (stiffness, damping and masses summed over the
axle), carrying one (c_a, k_a) actuator with the seed's bounds.

Defaults (`COMMONROAD`): the CommonRoad benchmark vehicle 1 (a Ford Escort),
M. Althoff, M. Koschi, S. Manzinger, "CommonRoad: Composable benchmarks for
motion planning on roads", IEEE Intelligent Vehicles Symposium 2017, and its
multi-body parameter set (vehicle parameters ``m_s, m_uf, m_ur, lf, lr, I_y_s,
K_sf, K_sdf, K_sr, K_sdr, K_zt``): sprung mass 1094.54 kg, a = 0.88392 m,
b = 1.50876 m, pitch inertia 1342.26 kg·m², per wheel spring 21 898.33 N/m,
damper 1459.39 N·s/m, tyre 189 785.55 N/m, each axle's unsprung mass 65.67 kg.
Each axle's actuator has the seed's bounds. `SEED` makes each axle the seed's
quarter car (Table I), so results connect to the paper.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .car import Geometry, point_lever
from .nonlinear import OFF, Nonlinearities
from .params import HALF_CAR_RANGES, ActuatorBounds, coerce_nonlinear

CORNERS = ("f", "r")
"""Corner names: front and rear axle."""


@dataclass(frozen=True)
class HalfCarParams(ActuatorBounds):
    """Physical parameters of a 4-DOF half car with a (c_a, k_a) actuator per axle."""

    m_s: float = 1094.542720290477
    """Sprung mass [kg]."""
    I_y: float = 1342.2597688480864
    """Pitch moment of inertia of the sprung mass about its centre of gravity [kg·m²]."""
    a: float = 0.88392
    """Centre of gravity to front axle [m]."""
    b: float = 1.50876
    """Centre of gravity to rear axle [m]."""
    m_wf: float = 65.67256321742863
    """Front axle unsprung mass [kg]."""
    m_wr: float = 65.67256321742863
    """Rear axle unsprung mass [kg]."""
    k_sf: float = 2 * 21898.332429625985
    """Front axle suspension stiffness (both wheels) [N/m]."""
    k_sr: float = 2 * 21898.332429625985
    """Rear axle suspension stiffness [N/m]."""
    c_sf: float = 2 * 1459.3902937206362
    """Front axle suspension damping [N·s/m]."""
    c_sr: float = 2 * 1459.3902937206362
    """Rear axle suspension damping [N·s/m]."""
    k_tf: float = 2 * 189785.5477234252
    """Front axle tyre stiffness [N/m]."""
    k_tr: float = 2 * 189785.5477234252
    """Rear axle tyre stiffness [N/m]."""
    c_tf: float = 0.0
    """Front axle tyre damping [N·s/m]."""
    c_tr: float = 0.0
    """Rear axle tyre damping [N·s/m]."""
    x_seat: float = 0.0
    """Driver's seat ahead of the centre of gravity [m] (for the seat acceleration)."""
    nonlinear: Nonlinearities = field(default_factory=lambda: OFF)
    """Plant nonlinearities of every corner's suspension and tyre (`vehicle.nonlinear`), all
    off by default; a mapping of its fields is accepted. Each corner gets the same terms,
    its own static tyre load (the unilateral tyre's W) and its own passive damping (the
    asymmetric damper's mean); the stiffnesses (bump stops, spring k_3) are per corner of
    the model, as k_s (the half car's corner is an axle: both wheels together)."""

    def __post_init__(self) -> None:
        coerce_nonlinear(self)
        self._validate(positive=("m_s", "I_y", "a", "b", "m_wf", "m_wr", "k_sf", "k_sr",
                                  "k_tf", "k_tr"),
                  nonnegative=("c_sf", "c_sr", "c_tf", "c_tr"), springs=("k_sf", "k_sr"),
                  dampers=("c_sf", "c_sr"), ranges=HALF_CAR_RANGES)

    @property
    def wheelbase(self) -> float:
        """a + b [m]."""
        return self.a + self.b

    def geometry(self) -> Geometry:
        return Geometry(T=np.stack([point_lever(x, y, 2) for x, y in self.corner_positions]),
                        m_body=np.array([self.m_s, self.I_y]),
                        k_s=np.array([self.k_sf, self.k_sr]),
                        c_s=np.array([self.c_sf, self.c_sr]),
                        m_w=np.array([self.m_wf, self.m_wr]),
                        k_t=np.array([self.k_tf, self.k_tr]),
                        c_t=np.array([self.c_tf, self.c_tr]), k_arb=np.zeros((2, 2)))

    @property
    def static_tyre_load(self) -> np.ndarray:
        """Static load on each axle's tyres (front, rear) [N]."""
        L = self.wheelbase
        return self.g * np.array([self.m_s * self.b / L + self.m_wf,
                                  self.m_s * self.a / L + self.m_wr])

    @property
    def corner_positions(self) -> tuple[tuple[float, float], ...]:
        """(x, y) of each corner (front, rear) from the centre of gravity [m], x forward and y
        to the left (ISO 8855): (a, 0), (−b, 0)."""
        return ((self.a, 0.0), (-self.b, 0.0))

    @property
    def corner_offsets(self) -> tuple[float, float]:
        """Distance of each axle behind the front axle [m]: (0, L)."""
        return (0.0, self.wheelbase)

    @property
    def seat_lever(self) -> np.ndarray:
        """Seat displacement per body DOF (z, θ): (1, −x_seat) (`car.point_lever`)."""
        return point_lever(self.x_seat, 0.0, 2)


COMMONROAD = HalfCarParams()
"""CommonRoad vehicle 1 (module docstring)."""

SEED = dataclasses.replace(
    COMMONROAD, m_s=900.0, I_y=900.0 * 1.25 * 1.25, a=1.25, b=1.25, m_wf=45.0, m_wr=45.0,
    k_sf=15000.0, k_sr=15000.0, c_sf=1500.0, c_sr=1500.0, k_tf=150000.0, k_tr=150000.0)
"""The seed's quarter car (Table I) as each axle: 900 kg sprung mass at a = b = 1.25 m with
I_y = m_s·a·b (dynamic index 1), so the axles decouple into two of the seed's quarter cars
(450 kg each, m_w = 45 kg, k = 15 000 N/m, c = 1500 N·s/m, tyre 150 000 N/m), each axle with
the seed's actuator bounds."""
