"""Sensor models: what a controller reads instead of the true observation.

A `SensorModel` is a frozen, validated spec; `SensorModel.build` makes the stateful,
batched `Sensor` for n cars with observations of d columns, of which the first
``n_measured`` are measured channels (the rest, a preview block, pass through: the
preview has its own error model). Per measured column j, at control instant t:

    y_j(t) = Q_j(x_j(t) + b_j + σ_j·ε_j(t)),    Q_j(v) = q_j·round(v/q_j)  (q_j = 0: v)

and the controller reads y(t − D) (D = ``delay`` control steps; before the episode has
D readings it reads y(0), the car at rest). x is the true observation column, in its
own units (the ``paper`` set: m/s); ε are independent standard normal draws of a seeded
generator, one stream per car and episode; b the bias, q the quantisation step (round
half to even, numpy's). Metrics, rewards and outputs use the true state: only the
observation changes (`rollout.Rollout.observe`).

The default spec is the ideal sensor and builds to None: the closed loop then returns
the true observation with no extra work, bit for bit as without sensors.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..common.validation import InputError, require

Channels = float | tuple[float, ...]
"""One value for every measured column, or one per column."""


def _channels(value: object, name: str, positive_or_zero: bool) -> Channels:
    """`value` as a float or a tuple of floats; InputError unless finite (and >= 0)."""
    def ok(v: object) -> bool:
        return (isinstance(v, numbers.Real) and not isinstance(v, bool)
                and math.isfinite(v) and (v >= 0 or not positive_or_zero))

    allowed = ("a finite number >= 0 or a list of them, one per observed column"
               if positive_or_zero else "a finite number or a list of them, one per "
               "observed column")
    if isinstance(value, (list, tuple, np.ndarray)):
        items = list(np.asarray(value, dtype=object).ravel()) if isinstance(
            value, np.ndarray) else list(value)
        require(len(items) >= 1 and all(ok(v) for v in items), name, value, allowed)
        return tuple(float(v) for v in items)
    require(ok(value), name, value, allowed)
    return float(value)


def validate(noise: object, bias: object, quantum: object, delay: object,
             prefix: str = "") -> tuple[Channels, Channels, Channels, int]:
    """The four settings normalised (floats or tuples, an int delay); `InputError` naming
    ``<prefix>noise`` etc. unless they are allowed."""
    noise = _channels(noise, f"{prefix}noise", True)
    bias = _channels(bias, f"{prefix}bias", False)
    quantum = _channels(quantum, f"{prefix}quantum", True)
    integer = isinstance(delay, numbers.Integral) and not isinstance(delay, bool)
    require(integer and delay >= 0, f"{prefix}delay", delay,
            "an integer number of control steps >= 0 (0 = no delay)")
    return noise, bias, quantum, int(delay)


def check_width(spec: SensorModel, n_measured: int, prefix: str = "") -> None:
    """`InputError` unless every per-column setting of `spec` has `n_measured` values."""
    for name in ("noise", "bias", "quantum"):
        value = getattr(spec, name)
        if isinstance(value, tuple):
            require(len(value) == n_measured, f"{prefix}{name}", list(value),
                    f"one value or {n_measured} (one per measured observation column)")


def _is_zero(value: Channels) -> bool:
    return all(v == 0 for v in (value if isinstance(value, tuple) else (value,)))


@dataclass(frozen=True)
class SensorModel:
    """Sensor errors on each measured observation column (see the module docstring).

    The defaults are the ideal sensor (the true observation, now).
    """

    noise: Channels = 0.0
    """Standard deviation σ of the Gaussian noise, in each column's unit; 0 = none."""
    bias: Channels = 0.0
    """Constant offset b added to each column, in its unit; 0 = none."""
    quantum: Channels = 0.0
    """Quantisation step q of each column, in its unit; 0 = none."""
    delay: int = 0
    """Measurement delay [control steps]; 0 = none."""
    seed: int = 0
    """Seed of the noise generator when none is given (`Sensor`); each reset draws the
    reset cars' noise for their whole episode from it, in car order."""

    def __post_init__(self) -> None:
        noise, bias, quantum, delay = validate(self.noise, self.bias, self.quantum,
                                               self.delay)
        for name, value in (("noise", noise), ("bias", bias), ("quantum", quantum),
                            ("delay", delay)):
            object.__setattr__(self, name, value)
        integer = isinstance(self.seed, numbers.Integral) and not isinstance(self.seed, bool)
        require(integer and self.seed >= 0, "sensor seed", self.seed, "an integer >= 0")

    @property
    def ideal(self) -> bool:
        """True for the ideal sensor: no noise, bias, quantisation or delay."""
        return (self.delay == 0 and _is_zero(self.noise) and _is_zero(self.bias)
                and _is_zero(self.quantum))

    @classmethod
    def relative(cls, fraction: float, rms: Sequence[float] | np.ndarray, **fields
                 ) -> SensorModel:
        """A spec whose noise σ_j is `fraction` of each column's RMS `rms[j]` (e.g. 0.01 for
        "1 % of each channel's passive RMS", `rollout.simulate.observation_rms`)."""
        f = _channels(fraction, "noise fraction", True)
        require(not isinstance(f, tuple), "noise fraction", fraction, "one number >= 0")
        r = _channels(tuple(np.asarray(rms, dtype=np.float64).ravel()), "rms", True)
        return cls(noise=tuple(f * v for v in r), **fields)

    def build(self, n: int, n_obs: int, steps: int, n_measured: int | None = None,
              rng: np.random.Generator | None = None) -> Sensor | None:
        """The stateful sensor of n cars, d = `n_obs` columns (the first `n_measured`
        measured; all if None), episodes of up to `steps` control steps; None if ideal."""
        if self.ideal:
            return None
        n_measured = n_obs if n_measured is None else int(n_measured)
        try:
            check_width(self, n_measured)
        except InputError as exc:
            raise ValueError(str(exc)) from None
        return Sensor(self, n, n_obs, n_measured, steps,
                      np.random.default_rng(self.seed) if rng is None else rng)


class Sensor:
    """The sensors of n cars: `read` turns true observations into sensed ones.

    State per car: the episode's noise draws (steps + 1, n_measured), drawn at `reset`
    (so a car's stream depends only on its generator, not on the batch), and a ring of
    the last D + 1 readings. `read` of the same car at the same instant is idempotent
    (the loop may observe a car twice at one instant).
    """

    def __init__(self, spec: SensorModel, n: int, n_obs: int, n_measured: int, steps: int,
                 rng: np.random.Generator) -> None:
        self.spec = spec
        self.n, self.n_obs, self.n_measured, self.steps = int(n), int(n_obs), int(
            n_measured), int(steps)
        if not 0 <= self.n_measured <= self.n_obs:
            raise ValueError(f"n_measured = {n_measured}: must be in 0..{n_obs}")
        m = self.n_measured
        self.rng = rng
        self.sigma = np.broadcast_to(np.asarray(spec.noise, dtype=np.float64), (m,)).copy()
        self.bias = np.broadcast_to(np.asarray(spec.bias, dtype=np.float64), (m,)).copy()
        self.quantum = np.broadcast_to(np.asarray(spec.quantum, dtype=np.float64), (m,)).copy()
        self._noisy = bool(np.any(self.sigma > 0))
        self._biased = bool(np.any(self.bias != 0))
        self._quantised = bool(np.any(self.quantum > 0))
        self._q = np.where(self.quantum > 0, self.quantum, 1.0)
        self.noise = (np.zeros((self.n, self.steps + 1, m)) if self._noisy else None)
        """σ·ε of each car at each instant 0..steps, (n, steps + 1, m); None without noise."""
        self.ring = np.zeros((self.n, spec.delay + 1, m))
        """The last D + 1 readings of each car, reading t at row t mod (D + 1)."""

    def reset(self, idx: np.ndarray, rngs: Sequence[np.random.Generator] | None = None
              ) -> None:
        """New episodes for cars `idx`: their noise for the whole episode is drawn, from
        ``rngs[i]`` for the i-th of them if given, else from the sensor's generator (one
        draw for all of them, in order)."""
        idx = np.asarray(idx, dtype=np.intp)
        self.ring[idx] = 0.0
        if self.noise is None or idx.size == 0:
            return
        shape = (self.steps + 1, self.n_measured)
        if rngs is None:
            eps = self.rng.standard_normal((idx.size,) + shape)
        else:
            if len(rngs) != idx.size:
                raise ValueError(f"{len(rngs)} generators for {idx.size} cars")
            eps = np.stack([r.standard_normal(shape) for r in rngs])
        self.noise[idx] = eps * self.sigma

    def read(self, obs: np.ndarray, t: np.ndarray, idx: np.ndarray | slice) -> np.ndarray:
        """Sensed observations (k, d) of cars `idx` whose true ones are `obs` at their
        instants `t` (k,) (steps past the episode's last use its last draw)."""
        m, D = self.n_measured, self.spec.delay
        idx = np.arange(self.n)[idx] if isinstance(idx, slice) else np.asarray(idx, np.intp)
        t = np.asarray(t, dtype=np.int64)
        y = obs[:, :m].copy() if self._biased or self._noisy or self._quantised else obs[:, :m]
        if self._biased:
            y += self.bias
        if self._noisy:
            y += self.noise[idx, np.minimum(t, self.steps)]
        if self._quantised:
            y = np.where(self.quantum > 0, np.round(y / self._q) * self._q, y)
        if D == 0:
            out = obs.copy()
            out[:, :m] = y
            return out
        self.ring[idx, t % (D + 1)] = y
        past = np.maximum(t - D, 0)
        out = obs.copy()
        out[:, :m] = self.ring[idx, past % (D + 1)]
        return out
