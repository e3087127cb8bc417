"""The VehicleModel protocol and its quarter-car implementation.

Everything above the physics (the rollout core, envs, evaluation) talks to a
vehicle only through this protocol, so a half or full car is added by
implementing it, without touching those layers.

Conventions. A vehicle has C corners, each with one wheel on the road and one
suspension between body and wheel. The normalised action has
``n_actuators`` columns in [−1, 1]; `actuator` maps it to the physical
setting, columns named by ``actuator_names`` in the same order (the
quarter car: ``("c_a", "k_a")``, the authors' order). Road input arrives per
corner: x_r of shape (n, C, m) over m equal sub-steps of a control step; the
rollout core samples corner c's road ``corner_offsets[c]`` metres behind the
first axle, so rear wheels see the front's profile later.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from ..common.validation import require
from . import quarter_car
from .jit_cache import kernel_array, read_only
from .linear import linear_plant
from .params import PAPER, QuarterCarParams, action_setting, actuator_to_action, force_setting


@runtime_checkable
class VehicleModel(Protocol):
    """A batched vehicle: pure functions of explicit state."""

    name: str
    """Model name ("quarter", ...)."""
    params: object
    """The model's frozen, validated parameter dataclass (written into every result)."""
    n_states: int
    """Length of one state vector S."""
    state_names: tuple[str, ...]
    """Names of the state components, in order."""
    n_actuators: int
    """Number of normalised action components in [−1, 1]."""
    actuator_names: tuple[str, ...]
    """Names of the physical setting's columns, in action order."""
    n_corners: int
    """Corners C (wheels on the road)."""
    corner_offsets: tuple[float, ...]
    """Distance of each corner's wheel behind the first axle [m] (road delay L/v)."""
    corner_tracks: tuple[int, ...]
    """Road track under each corner's wheel (0 left, 1 right; `roads.two_track`)."""
    uses_road_velocity: bool
    """Whether the road velocity matters (tyre damping c_w > 0); if not, v_r may be None."""
    static_tyre_load: float
    """Static load on one wheel [N] (the reference of tyre-load ratios)."""
    output_units: dict[str, str]
    """Unit of each named output of `outputs`."""

    def initial_state(self, x_r0: np.ndarray) -> np.ndarray:
        """At rest on the road heights x_r0 (n, C) [m]; shape (n, S)."""
        ...

    def actuator(self, action: np.ndarray) -> np.ndarray:
        """Normalised actions (n, n_actuators) → physical settings (n, n_actuators)."""
        ...

    def action(self, setting: np.ndarray) -> np.ndarray:
        """Inverse of `actuator` for settings inside the bounds."""
        ...

    def step(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
             v_r: np.ndarray | None, dt: float) -> np.ndarray:
        """Next state after one control step, the setting held; x_r, v_r (n, C, m)."""
        ...

    def step_dense(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
                   v_r: np.ndarray | None, dt: float
                   ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """`step`, plus the accelerations in true time over the step.

        Returns the next state and {name: (n, q)}: at least "a_b" (heave acceleration
        [m/s²]; later rotational ones by their output names) at q equally spaced
        instants t + (j + ½)·dt/q, j = 0..q−1, on the integrator's own grid (the
        quarter car: the middle of each internal RK4 step), so that a mean over them
        is a time average and each sample stands for dt/q of time. Only called when
        the caller asks for true-time outputs; `step` stays the fast path.
        """
        ...

    def sensors(self, state: np.ndarray, setting: np.ndarray) -> dict[str, np.ndarray]:
        """Per-corner readings (n, C): "v_b", "v_w", "deflection", "a_b" (with `setting`)."""
        ...

    def outputs(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
                v_r: np.ndarray | None) -> dict[str, np.ndarray]:
        """Named physical outputs at a state with a setting, x_r and v_r (n, C).

        At least: "a_b" (heave acceleration [m/s²], (n,)), "v_b" (heave velocity),
        "deflection", "tyre_force" (dynamic, positive pushes the wheel up),
        "actuator_force", "actuator_power" (F_a·(ẋ_b − ẋ_w)), each (n,) for one
        corner or (n, C); plus the setting's columns by name.
        """
        ...

    def linear_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """(A, B, C, D) of the passive model with ideal actuator forces, or None.

        In the state's order (`state_names`): ṡ = A s + B u, u = [x_r (C), f (C)], y = C s +
        D u, y = [deflections (C), heave acceleration]; read off the model's derivative
        (`vehicle.linear.linear_plant`, `LinearPlant.abcd`)."""
        ...


@dataclass(frozen=True)
class QuarterCar:
    """The 2-DOF quarter car with a controllable spring and damper (seed, Section II).

    State ``[x_b, x_w, ẋ_b, ẋ_w]``; setting ``[c_a, k_a]``, the action's order
    (a0 → c_a, a1 → k_a, `action_to_actuator`). With `force_max` the fully active force
    actuator instead: one action a ∈ [−1, 1] → setting ``[u]``, u = F_max·a [N] on the
    body (−u on the wheel), in parallel with the passive spring and damper.
    """

    params: QuarterCarParams = field(default_factory=lambda: PAPER)
    """Physical parameters."""
    force_max: float | None = None
    """Force actuator bound F_max [N]: u ∈ [−F_max, F_max]; None = the seed's (k_a, c_a)."""

    name = "quarter"
    n_states = 4
    state_names = quarter_car.STATE_NAMES
    n_corners = 1
    corner_offsets = (0.0,)
    corner_tracks = (0,)
    LINEAR_OUTPUTS = {"a_b": "m/s²", "v_b": "m/s", "deflection": "m",
                      "suspension_force": "N", "actuator_force": "N", "actuator_power": "W",
                      "tyre_force": "N", "c_a": "N·s/m", "k_a": "N/m"}
    """The outputs of the linear plant, with their units."""
    NONLINEAR_OUTPUTS = {"lift_off": "-", "bump_stop": "-"}
    """Added when a nonlinear term is on: 1.0 while the wheel is off the road (the tyre
    would have to pull) / a bump stop is engaged, else 0.0."""

    def __post_init__(self) -> None:
        if self.force_max is not None:
            f = self.force_max
            ok = isinstance(f, (int, float)) and not isinstance(f, bool) and math.isfinite(f)
            require(ok and f > 0, "force_max", f, "None or a force bound > 0 [N]")

    @property
    def n_actuators(self) -> int:
        return 2 if self.force_max is None else 1

    @property
    def actuator_names(self) -> tuple[str, ...]:
        return ("c_a", "k_a") if self.force_max is None else ("u",)

    @property
    def output_units(self) -> dict[str, str]:
        out = dict(self.LINEAR_OUTPUTS)
        if self.force_max is not None:
            del out["c_a"], out["k_a"]
            out["u"] = "N"
        if self.params.nonlinear.active:
            out.update(self.NONLINEAR_OUTPUTS)
        return out

    @property
    def uses_road_velocity(self) -> bool:
        return self.params.c_w > 0

    @property
    def static_tyre_load(self) -> float:
        return self.params.static_tyre_load

    def initial_state(self, x_r0: np.ndarray) -> np.ndarray:
        x_r0 = np.asarray(x_r0, dtype=np.float64).reshape(-1)
        s = np.zeros((x_r0.shape[0], 4))
        s[:, 0] = x_r0
        s[:, 1] = x_r0
        return s

    def actuator(self, action: np.ndarray) -> np.ndarray:
        if self.force_max is None:
            return action_setting(action, self.params)
        return force_setting(action, self.force_max, 1)

    def action(self, setting: np.ndarray) -> np.ndarray:
        setting = np.asarray(setting, dtype=np.float64)
        if self.force_max is not None:
            return np.clip(setting / self.force_max, -1.0, 1.0)
        return actuator_to_action(setting[..., 1], setting[..., 0], self.params)

    def _split(self, setting: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """(k_a, c_a, u) of a setting: the force actuator's u with k_a = c_a = 0."""
        if self.force_max is None:
            return setting[:, 1], setting[:, 0], None
        return 0.0, 0.0, setting[:, 0]

    def step(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
             v_r: np.ndarray | None, dt: float, rows: quarter_car.Rows | None = None
             ) -> np.ndarray:
        n = state.shape[0]
        x = x_r.reshape(n, -1)
        v = None if v_r is None else v_r.reshape(n, -1)
        k_a, c_a, u = self._split(setting)
        return quarter_car.step(state, k_a, c_a, x, self._table(rows), dt, v_r=v, u=u)[0]

    def step_dense(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
                   v_r: np.ndarray | None, dt: float, rows: quarter_car.Rows | None = None
                   ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        n = state.shape[0]
        x = x_r.reshape(n, -1)
        v = None if v_r is None else v_r.reshape(n, -1)
        k_a, c_a, u = self._split(setting)
        nxt, _, a_dense = quarter_car.step(state, k_a, c_a, x, self._table(rows), dt, v_r=v,
                                           dense=True, u=u)
        return nxt, {"a_b": a_dense}

    def sensors(self, state: np.ndarray, setting: np.ndarray,
                rows: quarter_car.Rows | None = None) -> dict[str, np.ndarray]:
        out = self._rows(state, setting, np.zeros((state.shape[0], 1)), None, rows)
        return {"v_b": state[:, 2:3], "v_w": state[:, 3:4],
                "deflection": out[1][:, None], "a_b": out[0][:, None]}

    def outputs(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
                v_r: np.ndarray | None, rows: quarter_car.Rows | None = None
                ) -> dict[str, np.ndarray]:
        out = dict(zip(quarter_car.OUTPUT_ROWS, self._rows(state, setting, x_r, v_r, rows),
                       strict=True))
        if not self.params.nonlinear.active:
            for name in quarter_car.NONLINEAR_OUTPUTS:
                del out[name]
        out["v_b"] = state[:, 2]
        out.update(zip(self.actuator_names, setting.T, strict=True))
        return out

    def param_rows(self, params: list[QuarterCarParams]) -> quarter_car.Rows:
        """Per-car parameters (one `QuarterCarParams` per car) in the kernels' form, for
        ``rows=`` of `step`, `outputs` and `sensors` (the envs' parameter spread)."""
        return quarter_car.rows(params)

    def _table(self, rows: quarter_car.Rows | None) -> quarter_car.Rows | QuarterCarParams:
        """Per-car parameter rows (the envs' parameter spread), or this model's params."""
        return self.params if rows is None else rows

    def _rows(self, state, setting, x_r, v_r, rows=None) -> np.ndarray:
        table = quarter_car.rows(self.params) if rows is None else rows
        state = kernel_array(state)
        setting = np.asarray(setting, dtype=np.float64)
        x = kernel_array(x_r[:, 0])
        v = x if v_r is None else kernel_array(v_r[:, 0])
        out = np.empty((len(quarter_car.OUTPUT_ROWS), state.shape[0]))
        if self.force_max is None:
            c_a, k_a = kernel_array(setting[:, 0]), kernel_array(setting[:, 1])
            u = quarter_car.NO_FORCE
        else:
            c_a = k_a = np.zeros(state.shape[0])
            u = kernel_array(setting[:, 0])
        quarter_car.outputs_kernel(state, c_a, k_a, u, x, v, v_r is not None,
                                   read_only(table.p), read_only(table.nl), out)
        return out

    def linear_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return linear_plant(self.params).abcd()
