"""`HalfCar` and `FullCar`: the `VehicleModel` protocol over `vehicle.car`'s equations.

The setting has two columns per corner in the action's order, corner-major:
``(c_a, k_a)`` of corner 0, then of corner 1, …; each pair maps from the
normalised action exactly as the quarter car's (`params.action_setting`, the
seed's asymmetric map with the params' bounds). With ``force_max`` the fully active
force actuator instead: one column per corner, u_c = F_max·clip(a_c) [N] on the body
(−u_c on the wheel), named ``u_<corner>`` (`params.force_setting`).

The nominal car (its own parameters, every nonlinear term off, the (c_a, k_a) actuator)
runs `vehicle.car`'s kernels; per-car parameters (``rows=``, the envs' parameter
spread), the nonlinear terms (``params.nonlinear``) or the force actuator run the
general kernels of `vehicle.car_general`, the same equations.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..common.validation import require
from . import car, car_general, full_car, half_car
from .linear import linear_plant
from .params import action_setting, actuator_to_action, force_setting


class CornerCar:
    """A rigid body on C corners (`vehicle.car`), any parameters with a ``geometry()``."""

    name = "corner-car"
    corner_names: tuple[str, ...] = ()
    body_names: tuple[str, ...] = ()
    params: object
    force_max: float | None = None
    NONLINEAR_OUTPUTS = {"lift_off": "-", "bump_stop": "-"}
    """Per-corner outputs added when a nonlinear term is on: 1.0 while the wheel is off the
    road / a bump stop is engaged, else 0.0."""

    def __post_init__(self) -> None:
        g = self.params.geometry()
        object.__setattr__(self, "geometry", g)
        D, C = g.n_dof, g.n_corners
        object.__setattr__(self, "n_states", 2 * (D + C))
        object.__setattr__(self, "n_corners", C)
        f = self.force_max
        if f is not None:
            ok = isinstance(f, (int, float)) and not isinstance(f, bool) and np.isfinite(f)
            require(ok and f > 0, "force_max", f, "None or a force bound > 0 [N]")
        kinds = ("c_a", "k_a") if f is None else ("u",)
        object.__setattr__(self, "n_actuators", len(kinds) * C)
        w = tuple(f"z_w_{c}" for c in self.corner_names)
        object.__setattr__(self, "state_names", (
            *self.body_names, *w, *(f"{n}_dot" for n in self.body_names),
            *(f"{n}_dot" for n in w)))
        object.__setattr__(self, "actuator_names", tuple(
            f"{k}_{c}" for c in self.corner_names for k in kinds))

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
        if self.force_max is not None:
            del units["c_a"], units["k_a"]
            units["u"] = "N"
        if self.geometry.n_dof == 3:
            units["a_roll"] = "rad/s²"
        if self.params.nonlinear.active:
            units.update(self.NONLINEAR_OUTPUTS)
        return units

    def _split(self, setting: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(c_a, k_a) per corner, each (n, C) (zeros with the force actuator)."""
        if self.force_max is not None:
            zero = np.zeros((setting.shape[0], self.n_corners))
            return zero, zero
        s = np.asarray(setting, dtype=np.float64).reshape(setting.shape[0], -1, 2)
        return s[:, :, 0], s[:, :, 1]

    def _force(self, setting: np.ndarray) -> np.ndarray | None:
        """The force actuator's u per corner (n, C) [N], None for the (c_a, k_a) actuator."""
        return None if self.force_max is None else np.asarray(setting, dtype=np.float64)

    def _table(self, rows):
        """The general kernels' parameter rows: per-car `rows` or this car's own (shared);
        None when the nominal kernels cover the run."""
        if car_general.is_nominal(self.params, self.force_max, rows):
            return None
        return car_general.rows(self.params) if rows is None else rows

    def param_rows(self, params: list) -> car_general.Rows:
        """Per-car parameters (one parameter set of this car's type per car) in the general
        kernels' form, for ``rows=`` of `step`, `outputs` and `sensors` (the envs'
        parameter spread)."""
        return car_general.rows(list(params))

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
        if self.force_max is not None:
            return force_setting(action, self.force_max, self.n_actuators)
        a = np.asarray(action, dtype=np.float64)
        return action_setting(a.reshape(a.shape[0], -1, 2), self.params).reshape(a.shape)

    def action(self, setting: np.ndarray) -> np.ndarray:
        if self.force_max is not None:
            return np.clip(np.asarray(setting, dtype=np.float64) / self.force_max, -1.0, 1.0)
        c_a, k_a = self._split(setting)
        return actuator_to_action(k_a, c_a, self.params).reshape(setting.shape)

    def _step(self, state, setting, x_r, v_r, dt, rows, dense):
        c_a, k_a = self._split(setting)
        table = self._table(rows)
        if table is None:
            return car.step(state, c_a, k_a, x_r, v_r, self.geometry, dt, dense=dense)
        return car_general.step(state, c_a, k_a, self._force(setting), x_r, v_r, self.geometry,
                                table, dt, dense=dense)

    def step(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
             v_r: np.ndarray | None, dt: float, rows: car_general.Rows | None = None
             ) -> np.ndarray:
        return self._step(state, setting, x_r, v_r, dt, rows, False)

    def step_dense(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
                   v_r: np.ndarray | None, dt: float, rows: car_general.Rows | None = None
                   ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """`step` and the body's accelerations in true time, (n, q) each: "a_b" (heave),
        "a_pitch", ["a_roll"], "a_seat", at the middle of each internal RK4 step."""
        nxt, acc = self._step(state, setting, x_r, v_r, dt, rows, True)
        out = {"a_b": acc[:, 0], "a_pitch": acc[:, 1],
               "a_seat": np.einsum("d,ndq->nq", self.params.seat_lever, acc)}
        if acc.shape[1] == 3:
            out["a_roll"] = acc[:, 2]
        return nxt, out

    def _signals(self, state, setting, x_r, v_r, rows):
        c_a, k_a = self._split(setting)
        table = self._table(rows)
        if table is None:
            return car.signals(state, c_a, k_a, x_r, v_r, self.geometry, self.params.seat_lever)
        return car_general.signals(state, c_a, k_a, self._force(setting), x_r, v_r,
                                   self.geometry, table, self.params.seat_lever)

    def sensors(self, state: np.ndarray, setting: np.ndarray,
                rows: car_general.Rows | None = None) -> dict[str, np.ndarray]:
        g = self.geometry
        corner, _ = self._signals(state, setting, 0.0, None, rows)
        return {"v_b": corner["v_corner"], "v_w": state[:, 2 * g.n_dof + g.n_corners:],
                "deflection": corner["deflection"], "a_b": corner["a_corner"]}

    def outputs(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
                v_r: np.ndarray | None, rows: car_general.Rows | None = None
                ) -> dict[str, np.ndarray]:
        g = self.geometry
        D = g.n_dof
        corner, body = self._signals(state, setting, x_r, v_r, rows)
        out = {"a_b": body[0], "v_b": state[:, D + g.n_corners], "x_b": state[:, 0],
               "a_pitch": body[1], "a_seat": body[D], "deflection": corner["deflection"],
               "suspension_force": corner["suspension_force"],
               "actuator_force": corner["actuator_force"],
               "actuator_power": corner["actuator_power"], "tyre_force": corner["tyre_force"]}
        if self.force_max is None:
            out["c_a"], out["k_a"] = self._split(setting)
        else:
            out["u"] = np.asarray(setting, dtype=np.float64)
        if D == 3:
            out["a_roll"] = body[2]
        if self.params.nonlinear.active:
            for name in self.NONLINEAR_OUTPUTS:
                out[name] = corner[name]
        return out

    def linear_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D): ṡ = A s + B u, u = [x_r (C), f_a (C)]; y = [deflections (C), ẍ_b]
        (`vehicle.linear.linear_plant`, read off the car's derivative)."""
        return linear_plant(self).abcd()


@dataclass(frozen=True)
class HalfCar(CornerCar):
    """The 4-DOF half car (`vehicle.half_car`): state [z, θ, z_w_f, z_w_r, ż, θ̇, ż_w_f,
    ż_w_r], setting [c_a_f, k_a_f, c_a_r, k_a_r]."""

    params: half_car.HalfCarParams = field(default_factory=lambda: half_car.COMMONROAD)
    """Physical parameters."""

    force_max: float | None = None
    """Force actuator bound F_max [N] per corner: u_c ∈ [−F_max, F_max]; None = the seed's
    (c_a, k_a) per corner."""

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

    force_max: float | None = None
    """Force actuator bound F_max [N] per corner; None = the seed's (c_a, k_a) per corner."""

    name = "full"
    corner_names = full_car.CORNERS
    body_names = ("z", "theta", "phi")

    def __post_init__(self) -> None:
        CornerCar.__post_init__(self)
