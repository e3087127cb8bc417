"""Road preview sensing: where the samples ahead are taken, and the sensor's errors.

A preview observation (``preview:N``, ``state-preview:N``, `rollout.observations`) holds
N samples of the road ahead of each wheel, relative to the height under it:
p_j = x̂_r(ahead_j) − x_r(t), j = 1..N. `PreviewModel` says what "ahead_j" is and
what the sensor gets wrong; it is a frozen, validated spec that `build` turns into the
stateful `PreviewSensor` of n cars.

**Where** (``basis``):

- ``"time"``: sample j is the road the wheel reaches j·spacing seconds later, at
  distance v·j·spacing [m] (v the car's speed). ``spacing=None`` means one control step
  dt: the samples are then read from the closed loop's own road grid (rows
  t + j·dt), the ideal preview of the observation tables (`rollout.observations`);
- ``"distance"``: sample j is the road j·spacing metres ahead, whatever the speed, so
  their spacing in time is spacing/v (a camera or lidar reads the road at fixed
  distances).

Every other case (a spacing, or the distance basis) samples the road profile itself at
the wheel's position plus the look-ahead, by the profile's linear interpolation
(`RoadProfile.height_at`), exactly as the closed loop samples the road under the wheel.
Before the road's start a wheel sees the first height, past its end the last.

**Errors** (``noise``, ``bias``, ``range``, ``beyond``), applied to the true p_j in
this order:

1. x̂ = x + bias + noise·ε, ε standard normal, independent per car, corner, sample and
   control step (each step the sensor reads the road afresh);
2. samples farther than ``range`` metres ahead (distance v·τ_j or d_j) are unavailable:
   ``beyond="zero"`` reports p_j = 0 (no information: level with the wheel's road),
   ``beyond="hold"`` repeats the farthest available sample (0 if none is in range).

The noise comes from a seeded generator per car: `simulate` seeds car i's from
``SeedSequence([seed, i])``; an env draws each episode's generator from its own (so a
vector env's sub-env i matches the single env with the same seed), and only if the noise
is not zero, so an error-free preview draws nothing.

Metrics always use the true road; only what the controller observes is in error.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..common.limits import MAX_SEED, require_memory
from ..common.validation import require
from ..roads.measured import MAX_ABS_HEIGHT
from ..roads.two_track import track_of

BASES = ("time", "distance")
"""Where the preview samples are taken: fixed times or fixed distances ahead."""
BEYOND = ("zero", "hold")
"""What an unavailable sample (beyond the range) reports."""


def _real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(
        value)


MAX_ERROR = MAX_ABS_HEIGHT
"""Largest preview noise or bias [m]: the largest height a road may have."""


def validate(basis: object, spacing: object, noise: object, bias: object, range_: object,
             beyond: object, seed: object = 0, prefix: str = "") -> None:
    """Raise `InputError` naming ``<prefix>basis`` etc. unless the values are allowed."""
    require(basis in BASES, f"{prefix}basis", basis, " or ".join(BASES))
    if spacing is not None:
        require(_real(spacing) and spacing > 0, f"{prefix}spacing", spacing,
                "None (one control step) or a finite number > 0 [s, or m for the "
                "distance basis]")
    require(basis == "time" or spacing is not None, f"{prefix}spacing", spacing,
            "a distance > 0 [m] for the distance basis")
    require(_real(noise) and 0 <= noise <= MAX_ERROR, f"{prefix}noise", noise,
            f"a standard deviation in [0, {MAX_ERROR:g}] [m]")
    require(_real(bias) and abs(bias) <= MAX_ERROR, f"{prefix}bias", bias,
            f"a number in [-{MAX_ERROR:g}, {MAX_ERROR:g}] [m]")
    if range_ is not None:
        require(_real(range_) and range_ > 0, f"{prefix}range", range_,
                "None (unlimited) or a finite distance > 0 [m]")
    require(beyond in BEYOND, f"{prefix}beyond", beyond, " or ".join(BEYOND))
    require(isinstance(seed, numbers.Integral) and not isinstance(seed, bool)
            and 0 <= seed <= MAX_SEED, f"{prefix}seed", seed, "an integer in [0, 2**63 - 1]")


@dataclass(frozen=True)
class PreviewModel:
    """Where the preview samples are and what the sensor gets wrong (module docstring).

    The defaults are the error-free preview one control step apart in time.
    """

    basis: str = "time"
    """"time" (samples j·spacing seconds ahead) or "distance" (j·spacing metres ahead)."""
    spacing: float | None = None
    """Sample spacing [s] (time) or [m] (distance); None = one control step (time only)."""
    noise: float = 0.0
    """Standard deviation of the Gaussian error of each sample [m]; 0 = none."""
    bias: float = 0.0
    """Constant error added to each sample [m]."""
    range: float | None = None
    """Farthest distance ahead the sensor sees [m]; None = unlimited."""
    beyond: str = "zero"
    """A sample beyond the range: "zero" (p_j = 0) or "hold" (the farthest one in range)."""
    seed: int = 0
    """Seed of the noise generators in `simulate` (car i: SeedSequence([seed, i]))."""

    def __post_init__(self) -> None:
        validate(self.basis, self.spacing, self.noise, self.bias, self.range, self.beyond,
                 self.seed)

    @property
    def on_grid(self) -> bool:
        """True if the samples are the closed loop's road-grid rows (time, one step apart)."""
        return self.basis == "time" and self.spacing is None

    @property
    def exact(self) -> bool:
        """True if the sensor makes no error (no noise, bias or range limit)."""
        return self.noise == 0 and self.bias == 0 and self.range is None

    @property
    def ideal(self) -> bool:
        """True for the ideal preview: on the grid and error-free (builds to None)."""
        return self.on_grid and self.exact

    def times(self, n_ahead: int, dt: float, speed: float) -> np.ndarray:
        """Look-ahead time of each sample [s], (n_ahead,), at `speed` [m/s]."""
        j = np.arange(1, n_ahead + 1, dtype=np.float64)
        if self.basis == "distance":
            return j * float(self.spacing) / speed
        return j * (dt if self.spacing is None else float(self.spacing))

    def distances(self, n_ahead: int, dt: float, speed: float) -> np.ndarray:
        """Look-ahead distance of each sample [m], (n_ahead,), at `speed` [m/s]."""
        j = np.arange(1, n_ahead + 1, dtype=np.float64)
        if self.basis == "distance":
            return j * float(self.spacing)
        return speed * j * (dt if self.spacing is None else float(self.spacing))

    def horizon(self, n_ahead: int, dt: float, speed: float) -> float:
        """Look-ahead time of the farthest sample [s]."""
        return float(self.times(n_ahead, dt, speed)[-1]) if n_ahead else 0.0

    def build(self, n: int, model, dt: float, steps: int, n_ahead: int
              ) -> PreviewSensor | None:
        """The stateful sensor of n cars of `model` (a `VehicleModel`) whose observation holds
        n_ahead samples, over episodes of `steps` control steps of dt [s]; None if ideal."""
        if self.ideal or n_ahead == 0:
            return None
        return PreviewSensor(self, n, model, float(dt), int(steps), int(n_ahead))


class PreviewSensor:
    """The preview of n cars: the true road ahead (off the grid: a table per episode) and
    the error model, with one noise generator per car (`PreviewModel`)."""

    def __init__(self, spec: PreviewModel, n: int, model, dt: float, steps: int,
                 n_ahead: int) -> None:
        self.spec, self.n, self.model = spec, n, model
        self.dt, self.steps, self.n_ahead = dt, steps, n_ahead
        C = model.n_corners
        self.table: np.ndarray | None = None
        """True heights ahead, (n, steps + 1, C, N) [m]; None on the grid."""
        if not spec.on_grid:
            require_memory(8.0 * n * (steps + 1) * C * n_ahead,
                           f"a preview table of {n} cars × {steps + 1} steps × {C} corners × "
                           f"{n_ahead} samples")
            self.table = np.zeros((n, steps + 1, C, n_ahead))
        self.distance = np.zeros((n, n_ahead))
        """Look-ahead distance of each car's samples [m] (its speed's)."""
        self.rngs: list[np.random.Generator | None] = [None] * n

    @property
    def needs_roads(self) -> bool:
        """True if `reset` needs the roads (the samples are off the closed loop's grid)."""
        return self.table is not None

    def reset(self, idx: np.ndarray, roads: Sequence | None, speeds: Sequence[float],
              rngs: Sequence[np.random.Generator] | None = None) -> None:
        """New episodes for cars `idx` on `roads` at `speeds` [m/s]; noise from `rngs` (one
        per car in idx), or SeedSequence([seed, i]) for car i if None."""
        spec = self.spec
        speeds = np.broadcast_to(np.asarray(speeds, dtype=np.float64), (len(idx),))
        if self.table is not None and roads is None:
            raise ValueError("this preview samples the road profile: reset needs the roads")
        for pos, i in enumerate(idx):
            v = float(speeds[pos])
            self.distance[i] = spec.distances(self.n_ahead, self.dt, v)
            if spec.noise > 0:
                self.rngs[i] = (rngs[pos] if rngs is not None else np.random.default_rng(
                    np.random.SeedSequence([spec.seed, int(i)])))
            if self.table is not None:
                self.table[i] = self._ahead(roads[pos], v)

    def _ahead(self, road, speed: float) -> np.ndarray:
        """True road heights ahead of each corner at each control instant, (steps + 1, C, N)."""
        m = self.model
        k = np.arange(self.steps + 1, dtype=np.float64)[:, None]
        look = self.spec.distances(self.n_ahead, self.dt, speed)[None, :]
        out = np.empty((self.steps + 1, m.n_corners, self.n_ahead))
        for c, (off, tr) in enumerate(zip(m.corner_offsets, m.corner_tracks, strict=True)):
            profile = track_of(road, tr)
            x0 = profile.distance[0] - off
            out[:, c] = profile.height_at(x0 + speed * self.dt * k + look)
        return out

    def true_ahead(self, cars: np.ndarray, t: np.ndarray) -> np.ndarray:
        """True heights ahead of cars at steps t (off the grid), (k, C, N) [m]."""
        return self.table[cars, np.minimum(t, self.steps)]

    def measure(self, preview: np.ndarray, cars: np.ndarray) -> np.ndarray:
        """The sensor's reading of the true preview p (k, C, N) [m] of `cars` (k,)."""
        spec = self.spec
        out = preview + spec.bias if spec.bias else preview.copy()
        if spec.noise > 0:
            C, N = preview.shape[1:]
            for pos, i in enumerate(cars):
                out[pos] += spec.noise * self.rngs[i].standard_normal((C, N))
        if spec.range is not None:
            seen = self.distance[cars] <= spec.range * (1 + 1e-12)       # (k, N)
            if spec.beyond == "zero":
                out = np.where(seen[:, None, :], out, 0.0)
            else:
                last = seen.sum(axis=1) - 1                 # distances increase with j
                held = np.take_along_axis(out, np.maximum(last, 0)[:, None, None]
                                          .repeat(out.shape[1], 1), axis=2)
                held = np.where((last >= 0)[:, None, None], held, 0.0)
                out = np.where(seen[:, None, :], out, held)
        return out
