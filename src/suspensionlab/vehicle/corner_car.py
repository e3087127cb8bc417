"""`HalfCar` and `FullCar`: the `VehicleModel` protocol over `vehicle.car`'s equations.

The setting has two columns per corner in the action's order, corner-major:
``(c_a, k_a)`` of corner 0, then of corner 1, …; each pair maps from the
normalised action exactly as the quarter car's (`params.action_setting`, the
seed's asymmetric map with the params' bounds).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import car, full_car, half_car
from .params import action_setting, actuator_to_action


class CornerCar:
    """A rigid body on C corners (`vehicle.car`), any parameters with a ``geometry()``."""

    name = "corner-car"
    corner_names: tuple[str, ...] = ()
    body_names: tuple[str, ...] = ()
    params: object

    def __post_init__(self) -> None:
        g = self.params.geometry()
        object.__setattr__(self, "geometry", g)
        D, C = g.n_dof, g.n_corners
        object.__setattr__(self, "n_states", 2 * (D + C))
        object.__setattr__(self, "n_corners", C)
        object.__setattr__(self, "n_actuators", 2 * C)
        w = tuple(f"z_w_{c}" for c in self.corner_names)
        object.__setattr__(self, "state_names", (
            *self.body_names, *w, *(f"{n}_dot" for n in self.body_names),
            *(f"{n}_dot" for n in w)))
        object.__setattr__(self, "actuator_names", tuple(
            f"{k}_{c}" for c in self.corner_names for k in ("c_a", "k_a")))

    @property
    def corner_offsets(self) -> tuple[float, ...]:
        return tuple(self.params.corner_offsets)

    @property
    def corner_tracks(self) -> tuple[int, ...]:
        return tuple(getattr(self.params, "corner_tracks", (0,) * self.n_corners))

    @property
    def uses_road_velocity(self) -> bool:
        return bool(np.any(self.geometry.c_t > 0))

    @property
    def static_tyre_load(self) -> np.ndarray:
        return self.params.static_tyre_load

    @property
    def output_units(self) -> dict[str, str]:
        units = {"a_b": "m/s²", "v_b": "m/s", "x_b": "m", "a_pitch": "rad/s²", "a_seat": "m/s²",
                 "deflection": "m", "suspension_force": "N", "actuator_force": "N",
                 "actuator_power": "W", "tyre_force": "N", "c_a": "N·s/m", "k_a": "N/m"}
        if self.geometry.n_dof == 3:
            units["a_roll"] = "rad/s²"
        return units

    def _split(self, setting: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = np.asarray(setting, dtype=np.float64).reshape(setting.shape[0], -1, 2)
        return s[:, :, 0], s[:, :, 1]

    def initial_state(self, x_r0: np.ndarray) -> np.ndarray:
        """At rest with every wheel on its road height and the body fitted to them (least
        squares: exact for two axles, and for four corners on a plane)."""
        x_r0 = np.asarray(x_r0, dtype=np.float64).reshape(-1, self.n_corners)
        g = self.geometry
        D, C = g.n_dof, g.n_corners
        s = np.zeros((x_r0.shape[0], self.n_states))
        s[:, :D] = np.linalg.lstsq(g.T, x_r0.T, rcond=None)[0].T
        level = np.all(x_r0 == x_r0[:, :1], axis=1)    # all wheels at one height: exactly
        s[level, 0] = x_r0[level, 0]                   # heave to it, no pitch or roll (no
        s[level, 1:D] = 0.0                            # rounding from the fit)
        s[:, D:D + C] = x_r0
        return s

    def actuator(self, action: np.ndarray) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        return action_setting(a.reshape(a.shape[0], -1, 2), self.params).reshape(a.shape)

    def action(self, setting: np.ndarray) -> np.ndarray:
        c_a, k_a = self._split(setting)
        return actuator_to_action(k_a, c_a, self.params).reshape(setting.shape)

    def step(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
             v_r: np.ndarray | None, dt: float) -> np.ndarray:
        c_a, k_a = self._split(setting)
        return car.step(state, c_a, k_a, x_r, v_r, self.geometry, dt)

    def step_dense(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
                   v_r: np.ndarray | None, dt: float
                   ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """`step` and the body's accelerations in true time, (n, q) each: "a_b" (heave),
        "a_pitch", ["a_roll"], "a_seat", at the middle of each internal RK4 step."""
        c_a, k_a = self._split(setting)
        nxt, acc = car.step(state, c_a, k_a, x_r, v_r, self.geometry, dt, dense=True)
        out = {"a_b": acc[:, 0], "a_pitch": acc[:, 1],
               "a_seat": np.einsum("d,ndq->nq", self.params.seat_lever, acc)}
        if acc.shape[1] == 3:
            out["a_roll"] = acc[:, 2]
        return nxt, out

    def sensors(self, state: np.ndarray, setting: np.ndarray) -> dict[str, np.ndarray]:
        c_a, k_a = self._split(setting)
        g = self.geometry
        corner, _ = car.signals(state, c_a, k_a, 0.0, None, g, self.params.seat_lever)
        return {"v_b": corner["v_corner"], "v_w": state[:, 2 * g.n_dof + g.n_corners:],
                "deflection": corner["deflection"], "a_b": corner["a_corner"]}

    def outputs(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
                v_r: np.ndarray | None) -> dict[str, np.ndarray]:
        c_a, k_a = self._split(setting)
        g = self.geometry
        D = g.n_dof
        corner, body = car.signals(state, c_a, k_a, x_r, v_r, g, self.params.seat_lever)
        out = {"a_b": body[0], "v_b": state[:, D + g.n_corners], "x_b": state[:, 0],
               "a_pitch": body[1], "a_seat": body[D], "deflection": corner["deflection"],
               "suspension_force": corner["suspension_force"],
               "actuator_force": corner["actuator_force"],
               "actuator_power": corner["actuator_power"], "tyre_force": corner["tyre_force"],
               "c_a": c_a, "k_a": k_a}
        if D == 3:
            out["a_roll"] = body[2]
        return out

    def linear_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D): ṡ = A s + B u, u = [x_r (C), f_a (C)]; y = [deflections (C), ẍ_b]."""
        A, B = car.linear_model(self.geometry)
        g = self.geometry
        D, C = g.n_dof, g.n_corners
        Cm = np.zeros((C + 1, self.n_states))
        Cm[:C, :D] = g.T
        Cm[:C, D:D + C] = -np.eye(C)
        Cm[C] = A[D + C]                       # heave acceleration row
        Dm = np.zeros((C + 1, 2 * C))
        Dm[C] = B[D + C]
        return A, B, Cm, Dm


@dataclass(frozen=True)
class HalfCar(CornerCar):
    """The 4-DOF half car (`vehicle.half_car`): state [z, θ, z_w_f, z_w_r, ż, θ̇, ż_w_f,
    ż_w_r], setting [c_a_f, k_a_f, c_a_r, k_a_r]."""

    params: half_car.HalfCarParams = field(default_factory=lambda: half_car.COMMONROAD)
    """Physical parameters."""

    name = "half"
    corner_names = half_car.CORNERS
    body_names = ("z", "theta")

    def __post_init__(self) -> None:
        CornerCar.__post_init__(self)


@dataclass(frozen=True)
class FullCar(CornerCar):
    """The 7-DOF full car (`vehicle.full_car`): state [z, θ, φ, four z_w, their rates],
    setting (c_a, k_a) per corner fl, fr, rl, rr."""

    params: full_car.FullCarParams = field(default_factory=lambda: full_car.COMMONROAD)
    """Physical parameters."""

    name = "full"
    corner_names = full_car.CORNERS
    body_names = ("z", "theta", "phi")

    def __post_init__(self) -> None:
        CornerCar.__post_init__(self)
