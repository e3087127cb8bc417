"""Actuator dynamics on the physical setting: first-order lag, transport delay, rate limit.

Each stage is an `Actuator` (batched, state per car, at rest at the passive setting 0),
and `Chain` composes them in order. All act column by column on the setting in its own
units (the quarter car: c_a [N·s/m], k_a [N/m]); the setting realised over step k
(t_k … t_{k+1}) is held over that step, as the ideal actuator's is.

- `Lag` (time constant τ [s]), exact discretisation of τ·ẏ = u − y with u held over
  the step: y_{k+1} = y_k + (1 − e^(−dt/τ))·(u_k − y_k). The setting realised over
  step k is y_{k+1}, the lag's output at the end of the step, so τ → 0 is the ideal
  actuator exactly and the realised setting after a unit step command at t_0 is
  1 − e^(−t_{k+1}/τ) (the step response at the end of each step).
- `Delay` (d control steps): the command of step k is realised over step k + d, a
  ring buffer of d rows per car; the first d steps of an episode realise 0.
- `RateLimit` (max change per second of each column [unit/s]): the realised setting
  moves towards the command by at most rate·dt per step.
- `SemiActive` (c_min, c_max): a damper that can only dissipate, k_a = 0 and
  c_a ∈ [c_min, c_max], c_min >= 0 (no state).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .base import Actuator


def lag_gain(dt: float, tau: float) -> float:
    """The lag's gain per step, 1 − e^(−dt/τ) (exact discretisation, u held over dt)."""
    return -math.expm1(-dt / tau)


def lag_update(y, command, alpha):
    """The lag's output after one step: y + α·(u − y) (numpy arrays or torch tensors)."""
    return y + alpha * (command - y)


def rate_update(y, command, step, clip):
    """The rate limit's output after one step: y moved towards u by at most ``step``
    (``clip(x, lo, hi)`` the array library's clip)."""
    return y + clip(command - y, -step, step)


def semi_active_update(setting, damping, stiffness, c_min, c_max, clip, copy):
    """The semi-active damper's setting: the `damping` columns clipped to [c_min, c_max],
    the `stiffness` columns 0, in a copy (numpy arrays or torch tensors: ``clip(x, lo, hi)``
    and ``copy(x)`` the array library's)."""
    out = copy(setting)
    out[:, damping] = clip(out[:, damping], c_min, c_max)
    out[:, stiffness] = 0.0
    return out


class _Stage:
    """Shape checks shared by the stages."""

    def __init__(self, n: int, n_actuators: int) -> None:
        self.n, self.n_actuators = int(n), int(n_actuators)

    def _check(self, command: np.ndarray) -> np.ndarray:
        command = np.asarray(command, dtype=np.float64)
        if command.shape != (self.n, self.n_actuators):
            raise ValueError(f"command has shape {command.shape}: must be "
                             f"({self.n}, {self.n_actuators})")
        return command


class Lag(_Stage):
    """First-order lag with time constant `tau` [s] (> 0), exact discretisation."""

    def __init__(self, n: int, n_actuators: int, tau: float) -> None:
        super().__init__(n, n_actuators)
        if not (math.isfinite(tau) and tau > 0):
            raise ValueError(f"tau = {tau!r}: must be a finite number > 0 [s]")
        self.tau = float(tau)
        self.y = np.zeros((self.n, self.n_actuators))
        """The lag's output (the setting realised over the last step), (n, A)."""
        self._dt = math.nan
        self._alpha = math.nan

    def reset(self, idx: np.ndarray) -> None:
        self.y[idx] = 0.0

    def apply(self, command: np.ndarray, dt: float) -> np.ndarray:
        command = self._check(command)
        if dt != self._dt:
            self._dt, self._alpha = dt, lag_gain(dt, self.tau)
        self.y = lag_update(self.y, command, self._alpha)
        return self.y.copy()


class Delay(_Stage):
    """Pure transport delay of `steps` control steps (an integer >= 1)."""

    def __init__(self, n: int, n_actuators: int, steps: int) -> None:
        super().__init__(n, n_actuators)
        if not (isinstance(steps, (int, np.integer)) and not isinstance(steps, bool)
                and steps >= 1):
            raise ValueError(f"steps = {steps!r}: must be an integer >= 1")
        self.steps = int(steps)
        self.buffer = np.zeros((self.steps, self.n, self.n_actuators))
        """Ring buffer: the commands of the last d steps, oldest at `head`."""
        self.head = 0

    def reset(self, idx: np.ndarray) -> None:
        # One head for every car: a reset car's rows are all 0, so it realises 0 for the
        # next d steps whatever the head's position.
        self.buffer[:, idx] = 0.0

    def apply(self, command: np.ndarray, dt: float) -> np.ndarray:
        command = self._check(command)
        out = self.buffer[self.head].copy()
        self.buffer[self.head] = command
        self.head = (self.head + 1) % self.steps
        return out


class RateLimit(_Stage):
    """Rate limit: each column changes by at most ``rate[j]·dt`` per step.

    Parameters
    ----------
    rate : float or sequence of float, [setting unit/s]
        Largest rate of change of each column (one value for all), each > 0.
    """

    def __init__(self, n: int, n_actuators: int, rate: float | Sequence[float]) -> None:
        super().__init__(n, n_actuators)
        r = np.broadcast_to(np.asarray(rate, dtype=np.float64), (self.n_actuators,)).copy()
        if not (np.all(np.isfinite(r)) and np.all(r > 0)):
            raise ValueError(f"rate = {rate!r}: must be finite numbers > 0 [unit/s]")
        self.rate = r
        self.y = np.zeros((self.n, self.n_actuators))
        """The setting realised over the last step, (n, A)."""

    def reset(self, idx: np.ndarray) -> None:
        self.y[idx] = 0.0

    def apply(self, command: np.ndarray, dt: float) -> np.ndarray:
        command = self._check(command)
        self.y = rate_update(self.y, command, self.rate * dt, np.clip)
        return self.y.copy()


class Chain:
    """Stages applied in order (the first sees the command, the last gives the setting)."""

    def __init__(self, stages: Sequence[Actuator]) -> None:
        if not stages:
            raise ValueError("a Chain needs at least one stage")
        self.stages = tuple(stages)
        self.n, self.n_actuators = stages[0].n, stages[0].n_actuators
        for s in self.stages:
            if (s.n, s.n_actuators) != (self.n, self.n_actuators):
                raise ValueError(f"stage {type(s).__name__} is for ({s.n}, {s.n_actuators}) "
                                 f"settings, the chain for ({self.n}, {self.n_actuators})")

    def reset(self, idx: np.ndarray) -> None:
        for s in self.stages:
            s.reset(idx)

    def apply(self, command: np.ndarray, dt: float) -> np.ndarray:
        for s in self.stages:
            command = s.apply(command, dt)
        return command


class SemiActive(_Stage):
    """A semi-active damper: only the damping columns act, each clipped to [c_min, c_max]
    with c_min >= 0; the stiffness columns are 0. Its force F_a = −c_a·ḋ then dissipates:
    F_a·ḋ = −c_a·ḋ² <= 0 at every instant.

    Parameters
    ----------
    damping, stiffness : sequence of int
        Setting columns of the added damping c_a and the added stiffness k_a.
    c_min, c_max : float, [N·s/m]
        Damping range, 0 <= c_min < c_max.
    """

    def __init__(self, n: int, n_actuators: int, damping: Sequence[int],
                 stiffness: Sequence[int], c_min: float, c_max: float) -> None:
        super().__init__(n, n_actuators)
        if not (math.isfinite(c_min) and math.isfinite(c_max) and 0 <= c_min < c_max):
            raise ValueError(f"(c_min, c_max) = ({c_min!r}, {c_max!r}): must be finite "
                             "with 0 <= c_min < c_max [N·s/m]")
        self.damping, self.stiffness = list(damping), list(stiffness)
        self.c_min, self.c_max = float(c_min), float(c_max)

    def reset(self, idx: np.ndarray) -> None:
        pass                                                    # no state

    def apply(self, command: np.ndarray, dt: float) -> np.ndarray:
        return semi_active_update(self._check(command), self.damping, self.stiffness,
                                  self.c_min, self.c_max, np.clip, np.copy)
