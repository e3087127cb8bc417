"""Two-track roads: left and right wheel paths, for the full car.

A `TwoTrackRoad` holds one `RoadProfile` per track; a vehicle corner reads the
track its wheel runs on (`VehicleModel.corner_tracks`), ``corner_offsets``
metres behind the front axle. A plain `RoadProfile` is the same road under
both tracks (no roll excitation).

Random tracks (`iso8608_two_track`) follow the isotropic road model of Dodds
and Robson (C. J. Dodds, J. D. Robson, "The description of road surface
roughness", J. Sound Vib. 31(2), 1973; J. D. Robson, "The application of
isotropy in road surface modelling", J. Sound Vib. 1978): a homogeneous,
isotropic random surface whose every straight profile has the ISO 8608 PSD
G_d(n) = G_d(n0)·(n/n0)^−2. For w = 2 its two-dimensional spectrum is
∝ κ^−3, and the cross-spectrum of two parallel tracks a distance B apart is

    G_LR(n) = G_d(n) · γ(n),   γ(n) = 2π·n·B · K_1(2π·n·B)

(K_1 the modified Bessel function of the second kind; γ → 1 as n → 0, and
long waves are common to both tracks). The right track is built from the
left one and an independent road of the same class, line by line on the
FFT grid: Z_R = γ·Z_L + sqrt(1 − γ²)·Z_I, so each track has PSD G_d exactly
in expectation and their coherence (magnitude squared) is γ²
(tests/test_roads_two_track.py checks both against Welch estimates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.validation import require, require_positive
from .iso8608 import iso8608_road
from .profile import RoadProfile


def isotropic_coherence(n: np.ndarray, track: float) -> np.ndarray:
    """γ(n) = 2πnB·K_1(2πnB) of the isotropic w = 2 surface (module docstring) [-].

    Parameters
    ----------
    n : ndarray, [cycles/m]
    track : float, [m]
        Distance B between the two wheel paths.
    """
    from scipy.special import k1  # here: every simulation imports this module, few draw roads

    x = 2 * np.pi * np.abs(np.asarray(n, dtype=np.float64)) * track
    out = np.ones_like(x)
    pos = x > 0
    out[pos] = x[pos] * k1(x[pos])
    return out


@dataclass(frozen=True, eq=False)
class TwoTrackRoad:
    """Left and right wheel paths (track 0 and 1) on a common distance axis."""

    left: RoadProfile
    """Track 0 [m]."""
    right: RoadProfile
    """Track 1 [m]."""
    name: str = "two-track"
    """Label for records and figures."""

    @property
    def tracks(self) -> tuple[RoadProfile, RoadProfile]:
        return (self.left, self.right)

    @property
    def distance(self) -> np.ndarray:
        """The left track's distances [m] (both start at the same distance)."""
        return self.left.distance

    @property
    def length(self) -> float:
        """Covered distance of the shorter track [m]."""
        return min(self.left.length, self.right.length)

    def track(self, index: int) -> RoadProfile:
        """Track `index` (0 left, 1 right)."""
        return self.tracks[index]

    @property
    def height(self) -> np.ndarray:
        """The left track's heights [m]: where one track is read (a quarter or half car),
        a two-track road is its left track."""
        return self.left.height

    def sample(self, speed: float, dt: float, n_samples: int, x0: float | None = None
               ) -> np.ndarray:
        """The left track sampled in time (`RoadProfile.sample`)."""
        return self.left.sample(speed, dt, n_samples, x0)


def track_of(road: RoadProfile | TwoTrackRoad, index: int) -> RoadProfile:
    """The profile under track `index`: a plain profile serves every track."""
    return road.track(index) if isinstance(road, TwoTrackRoad) else road


def iso8608_two_track(road_class: str | float, length: float, rng: np.random.Generator,
                      track: float = 1.5, dx: float = 0.05) -> TwoTrackRoad:
    """Left and right ISO 8608 tracks `track` metres apart with the isotropic coherence.

    Parameters
    ----------
    road_class : str or float
        Class letter A–H or G_d(n0) [m³] (`iso8608_road`).
    length : float, [m]
    rng : numpy.random.Generator
        Draws the left road, then the independent one (two `iso8608_road` calls).
    track : float, [m]
        Wheel-path distance B (the car's track width).
    dx : float, [m]
    """
    require_positive(track, "track")
    left = iso8608_road(road_class, length, rng, dx=dx)
    other = iso8608_road(road_class, length, rng, dx=dx)
    z_l, z_o = left.height[:-1], other.height[:-1]          # one period of each
    N = z_l.size
    n = np.fft.rfftfreq(N, d=dx)
    gamma = isotropic_coherence(n, track)
    z_r = np.fft.irfft(gamma * np.fft.rfft(z_l) + np.sqrt(1.0 - gamma**2) * np.fft.rfft(z_o),
                       n=N)
    right = RoadProfile(left.distance, np.append(z_r, z_r[0]), name=f"{left.name}:right")
    require(right.height.shape == left.height.shape, "track", track, "a valid width")
    return TwoTrackRoad(RoadProfile(left.distance, left.height, name=f"{left.name}:left"),
                        right, name=f"{left.name}:two-track")
