"""The VehicleModel protocol and its quarter-car implementation.

Everything above the physics (simulation, envs, evaluation) talks to a vehicle
through this protocol, so a half or full car can be added later by
implementing it, without touching those layers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from . import quarter_car
from .params import PAPER, QuarterCarParams, action_to_actuator


@runtime_checkable
class VehicleModel(Protocol):
    """A batched vehicle: pure functions of explicit state."""

    n_states: int
    """Length of one state vector."""
    n_actuators: int
    """Number of normalized action components in [-1, 1]."""
    state_names: tuple[str, ...]
    """Names of the state components, in order."""
    output_names: tuple[str, ...]
    """Names of the keys `outputs` returns."""

    def initial_state(self, x_r0: np.ndarray) -> np.ndarray:
        """At rest on the road heights x_r0 (n,) [m]; shape (n, n_states)."""
        ...

    def actuator(self, action: np.ndarray) -> np.ndarray:
        """Normalized actions (n, n_actuators) → physical actuator settings (n, n_actuators)."""
        ...

    def step(self, state: np.ndarray, actuator: np.ndarray, x_r: np.ndarray, dt: float,
             v_r: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Next state and body acceleration at the start of the step.

        x_r (n,) or (n, m) road heights held over m sub-steps; v_r the road
        velocities over the same sub-steps (zero if None).
        """
        ...

    def outputs(self, state: np.ndarray, actuator: np.ndarray, x_r: np.ndarray,
                v_r: np.ndarray | float = 0.0) -> dict[str, np.ndarray]:
        """Named physical outputs (forces, deflection) at a state, each shape (n,)."""
        ...


@dataclass(frozen=True)
class QuarterCar:
    """The 2-DOF quarter car with a controllable spring and damper (seed, Section II).

    The actuator setting is ``[k_a, c_a]``: the normalized action ``[a0, a1]``
    maps a0 → c_a and a1 → k_a (the authors' order, `action_to_actuator`).
    """

    params: QuarterCarParams = field(default_factory=lambda: PAPER)
    """Physical parameters."""

    n_states: int = 4
    n_actuators: int = 2
    state_names: tuple[str, ...] = ("x_b", "x_w", "v_b", "v_w")
    output_names: tuple[str, ...] = ("deflection", "suspension_force", "actuator_force",
                                     "tyre_force")

    def initial_state(self, x_r0: np.ndarray) -> np.ndarray:
        x_r0 = np.atleast_1d(np.asarray(x_r0, dtype=np.float64))
        s = np.zeros((x_r0.shape[0], 4))
        s[:, 0] = x_r0
        s[:, 1] = x_r0
        return s

    def actuator(self, action: np.ndarray) -> np.ndarray:
        k_a, c_a = action_to_actuator(action, self.params)
        return np.stack([k_a, c_a], axis=-1)

    def step(self, state: np.ndarray, actuator: np.ndarray, x_r: np.ndarray, dt: float,
             v_r: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        return quarter_car.step(state, actuator[:, 0], actuator[:, 1], x_r, self.params, dt,
                                v_r=v_r)

    def outputs(self, state: np.ndarray, actuator: np.ndarray, x_r: np.ndarray,
                v_r: np.ndarray | float = 0.0) -> dict[str, np.ndarray]:
        k_a, c_a = actuator[:, 0], actuator[:, 1]
        return {
            "deflection": state[:, 0] - state[:, 1],
            "suspension_force": quarter_car.suspension_force(state, k_a, c_a, self.params),
            "actuator_force": quarter_car.actuator_force(state, k_a, c_a),
            "tyre_force": quarter_car.tyre_force(state, x_r, self.params, v_r),
        }
