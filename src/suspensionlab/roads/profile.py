"""A road is a spatial profile (distance, height) sampled in time at a vehicle speed."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class RoadProfile:
    """Road height along the path, linearly interpolated between samples.

    Beyond the last sample the height stays at the last value (and before the
    first, at the first).
    """

    distance: np.ndarray
    """Distance along the road, strictly increasing [m]."""
    height: np.ndarray
    """Road height x_r at each distance [m]."""
    name: str = "road"
    """Label for records and figures."""

    def __post_init__(self) -> None:
        d = np.asarray(self.distance, dtype=np.float64)
        z = np.asarray(self.height, dtype=np.float64)
        if d.ndim != 1 or z.shape != d.shape or d.size < 2:
            raise ValueError(f"road {self.name!r}: distance and height must be 1-D of equal "
                             f"length >= 2, got {d.shape} and {z.shape}")
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(z))):
            raise ValueError(f"road {self.name!r}: distance and height must be finite")
        if np.any(np.diff(d) <= 0):
            raise ValueError(f"road {self.name!r}: distance must be strictly increasing")
        object.__setattr__(self, "distance", d)
        object.__setattr__(self, "height", z)

    @property
    def length(self) -> float:
        """Covered distance [m]."""
        return float(self.distance[-1] - self.distance[0])

    def height_at(self, x: np.ndarray) -> np.ndarray:
        """x_r at distances x [m]."""
        return np.interp(x, self.distance, self.height)

    def sample(self, speed: float, dt: float, n_samples: int, x0: float | None = None
               ) -> np.ndarray:
        """Heights seen at constant speed: x_r(k·dt) = z(x0 + speed·k·dt), k = 0..n_samples−1.

        Parameters
        ----------
        speed : float, [m/s]
        dt : float, [s]
            Sampling interval in time.
        n_samples : int
        x0 : float, optional, [m]
            Start distance; the profile's first distance if omitted.
        """
        if not (speed > 0 and np.isfinite(speed)):
            raise ValueError(f"speed = {speed!r}: must be a finite number > 0 [m/s]")
        start = self.distance[0] if x0 is None else x0
        return self.height_at(start + speed * dt * np.arange(n_samples))
