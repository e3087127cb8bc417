"""Full car (7 DOF: heave z, pitch θ, roll φ, four wheels): parameters and presets.

The equations are `vehicle.car`'s with D = 3 body DOFs and C = 4 corners,
front-left, front-right, rear-left, rear-right at (a, ±t_f/2) and (−b, ±t_r/2)
from the centre of gravity in ISO 8855's axes (x forward, y to the left, z up; pitch θ
positive nose down, roll φ positive right side down, so corner (x, y) moves by
z − x·θ + y·φ), each with one (c_a, k_a) actuator
with the seed's bounds, and optional anti-roll bars front and rear.

Defaults (`COMMONROAD`): the CommonRoad benchmark vehicle 1 (a Ford Escort;
Althoff, Koschi, Manzinger, IEEE IV 2017, multi-body parameter set): sprung
mass 1094.54 kg, pitch and roll inertia 1342.26 and 244.05 kg·m², a = 0.88392,
b = 1.50876 m, tracks 1.389888 / 1.423416 m, per wheel: spring 21 898.33 N/m,
damper 1459.39 N·s/m, tyre 189 785.55 N/m, unsprung mass 32.84 kg (half an
axle's 65.67 kg). No anti-roll bars by default (k_arb_f = k_arb_r = 0).
`SEED` makes every corner the seed's quarter car (Table I).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .car import Geometry, point_lever
from .nonlinear import OFF, Nonlinearities
from .params import FULL_CAR_RANGES, ActuatorBounds, coerce_nonlinear

CORNERS = ("fl", "fr", "rl", "rr")
"""Corner names: front-left, front-right, rear-left, rear-right."""

_W = 21898.332429625985
_C = 1459.3902937206362
_T = 189785.5477234252
_M = 65.67256321742863 / 2


@dataclass(frozen=True)
class FullCarParams(ActuatorBounds):
    """Physical parameters of a 7-DOF full car with a (c_a, k_a) actuator per corner."""

    m_s: float = 1094.542720290477
    """Sprung mass [kg]."""
    I_y: float = 1342.2597688480864
    """Pitch moment of inertia of the sprung mass [kg·m²]."""
    I_x: float = 244.04723069965206
    """Roll moment of inertia of the sprung mass [kg·m²]."""
    a: float = 0.88392
    """Centre of gravity to front axle [m]."""
    b: float = 1.50876
    """Centre of gravity to rear axle [m]."""
    t_f: float = 1.389888
    """Front track width [m]."""
    t_r: float = 1.423416
    """Rear track width [m]."""
    m_wf: float = _M
    """Unsprung mass of each front wheel [kg]."""
    m_wr: float = _M
    """Unsprung mass of each rear wheel [kg]."""
    k_sf: float = _W
    """Suspension stiffness of each front wheel [N/m]."""
    k_sr: float = _W
    """Suspension stiffness of each rear wheel [N/m]."""
    c_sf: float = _C
    """Suspension damping of each front wheel [N·s/m]."""
    c_sr: float = _C
    """Suspension damping of each rear wheel [N·s/m]."""
    k_tf: float = _T
    """Tyre stiffness of each front wheel [N/m]."""
    k_tr: float = _T
    """Tyre stiffness of each rear wheel [N/m]."""
    c_tf: float = 0.0
    """Tyre damping of each front wheel [N·s/m]."""
    c_tr: float = 0.0
    """Tyre damping of each rear wheel [N·s/m]."""
    k_arb_f: float = 0.0
    """Front anti-roll bar as a vertical stiffness between the two wheels' deflections [N/m]."""
    k_arb_r: float = 0.0
    """Rear anti-roll bar [N/m]."""
    x_seat: float = 0.0
    """Driver's seat ahead of the centre of gravity [m]."""
    y_seat: float = 0.0
    """Driver's seat to the left of the centre of gravity [m]."""
    nonlinear: Nonlinearities = field(default_factory=lambda: OFF)
    """Plant nonlinearities of every corner's suspension and tyre (`vehicle.nonlinear`), all
    off by default; a mapping of its fields is accepted. Each corner gets the same terms,
    its own static tyre load (the unilateral tyre's W) and its own passive damping (the
    asymmetric damper's mean); the stiffnesses (bump stops, spring k_3) are per corner of
    the model, as k_s (the half car's corner is an axle: both wheels together)."""

    def __post_init__(self) -> None:
        coerce_nonlinear(self)
        self._validate(positive=("m_s", "I_y", "I_x", "a", "b", "t_f", "t_r", "m_wf", "m_wr",
                                  "k_sf", "k_sr", "k_tf", "k_tr"),
                  nonnegative=("c_sf", "c_sr", "c_tf", "c_tr", "k_arb_f", "k_arb_r"),
                  springs=("k_sf", "k_sr"), dampers=("c_sf", "c_sr"), ranges=FULL_CAR_RANGES)

    @property
    def wheelbase(self) -> float:
        """a + b [m]."""
        return self.a + self.b

    def geometry(self) -> Geometry:
        k_arb = np.zeros((4, 4))
        for (left, right), k in (((0, 1), self.k_arb_f), ((2, 3), self.k_arb_r)):
            k_arb[left, left] = k_arb[right, right] = k
            k_arb[left, right] = k_arb[right, left] = -k
        return Geometry(
            T=np.stack([point_lever(x, y, 3) for x, y in self.corner_positions]),
            m_body=np.array([self.m_s, self.I_y, self.I_x]),
            k_s=np.array([self.k_sf, self.k_sf, self.k_sr, self.k_sr]),
            c_s=np.array([self.c_sf, self.c_sf, self.c_sr, self.c_sr]),
            m_w=np.array([self.m_wf, self.m_wf, self.m_wr, self.m_wr]),
            k_t=np.array([self.k_tf, self.k_tf, self.k_tr, self.k_tr]),
            c_t=np.array([self.c_tf, self.c_tf, self.c_tr, self.c_tr]), k_arb=k_arb)

    @property
    def static_tyre_load(self) -> np.ndarray:
        """Static load on each wheel (fl, fr, rl, rr) [N]."""
        L = self.wheelbase
        front = self.m_s * self.b / L / 2 + self.m_wf
        rear = self.m_s * self.a / L / 2 + self.m_wr
        return self.g * np.array([front, front, rear, rear])

    @property
    def corner_positions(self) -> tuple[tuple[float, float], ...]:
        """(x, y) of each wheel (fl, fr, rl, rr) from the centre of gravity [m], x forward and
        y to the left (ISO 8855): (a, ±t_f/2), (−b, ±t_r/2)."""
        yf, yr = self.t_f / 2, self.t_r / 2
        return ((self.a, yf), (self.a, -yf), (-self.b, yr), (-self.b, -yr))

    @property
    def corner_offsets(self) -> tuple[float, ...]:
        """Distance of each wheel behind the front axle [m]."""
        return (0.0, 0.0, self.wheelbase, self.wheelbase)

    @property
    def corner_tracks(self) -> tuple[int, ...]:
        """Road track under each wheel: 0 left, 1 right."""
        return (0, 1, 0, 1)

    @property
    def seat_lever(self) -> np.ndarray:
        """Seat displacement per body DOF (z, θ, φ): (1, −x_seat, y_seat)
        (`car.point_lever`)."""
        return point_lever(self.x_seat, self.y_seat, 3)


COMMONROAD = FullCarParams()
"""CommonRoad vehicle 1 (module docstring)."""

SEED = dataclasses.replace(
    COMMONROAD, m_s=1800.0, I_y=1800.0 * 1.25 * 1.25, I_x=1800.0 * 0.75 * 0.75, a=1.25,
    b=1.25, t_f=1.5, t_r=1.5, m_wf=45.0, m_wr=45.0, k_sf=15000.0, k_sr=15000.0, c_sf=1500.0,
    c_sr=1500.0, k_tf=150000.0, k_tr=150000.0)
"""The seed's quarter car (Table I) at every corner: 1800 kg sprung mass (450 kg per corner)
at a = b = 1.25 m, tracks 1.5 m, I_y = m_s·a·b and I_x = m_s·(t/2)², wheels of 45 kg,
springs 15 000 N/m, dampers 1500 N·s/m, tyres 150 000 N/m and the seed's actuator at each.
(A rigid body has three DOF for four corners, so they cannot decouple as the half car's
axles do: heave and pitch on equal left and right roads match the half car `half_car.SEED`
with the axle values summed.)"""
