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

`TwoTrackLines` makes K such roads at once (the envs' resets): per road the same two phase
draws and the same transforms, on 2-D arrays in blocks of rows, so the same heights to the
bit; `iso8608_two_track` is it with K = 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.validation import InputError, require, require_positive
from ..vehicle.threads import pick_kernel
from .iso8608 import BATCH_ROWS, PARALLEL_MIN_ROADS, IsoLines, _fft_rows, run_row_slices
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


def _two_track_rows(phases: np.ndarray, lines: IsoLines, gamma: np.ndarray, mix: np.ndarray,
                    out: np.ndarray) -> None:
    """Heights (K, 2, N + 1) of roads with phases (K, 2, n_lines), `BATCH_ROWS` at a time on
    the calling thread: left = the ISO road of phases[:, 0], I = that of phases[:, 1],
    right = irfft(γ·rfft(left) + sqrt(1 − γ²)·rfft(I)) over one period (N samples)."""
    n_int = lines.n_int
    other = np.empty((min(BATCH_ROWS, phases.shape[0]), n_int + 1))
    for s in range(0, phases.shape[0], BATCH_ROWS):
        p = phases[s:s + BATCH_ROWS]
        left, o = out[s:s + p.shape[0], 0], other[:p.shape[0]]
        _fft_rows(p[:, 0], lines.k, lines.amplitude, n_int, left)
        _fft_rows(p[:, 1], lines.k, lines.amplitude, n_int, o)
        spec = gamma * np.fft.rfft(left[:, :n_int], axis=1)
        spec += mix * np.fft.rfft(o[:, :n_int], axis=1)
        right = out[s:s + p.shape[0], 1]
        np.fft.irfft(spec, n=n_int, axis=1, out=right[:, :n_int])
        right[:, n_int] = right[:, 0]


def _two_track_rows_threaded(phases: np.ndarray, lines: IsoLines, gamma: np.ndarray,
                             mix: np.ndarray, out: np.ndarray) -> None:
    """`_two_track_rows` with the roads split over Python threads; the same numbers."""
    run_row_slices(lambda p, o: _two_track_rows(p, lines, gamma, mix, o), phases.shape[0],
                   (phases, out))


class TwoTrackLines:
    """The batched generator of `iso8608_two_track`'s roads of one class, length, track and
    step: K roads at once.

    ``lines.heights(lines.draw_many(rngs))[i]`` is, track by track, exactly ``(road.left.height,
    road.right.height)`` of ``iso8608_two_track(road_class, length, rngs[i], track, dx)``: the
    same two phase draws per road (the left road's, then the independent one's), the same
    spectra and transforms (numpy's FFT of a 2-D array along its rows gives each row's 1-D
    transform), in blocks of `BATCH_ROWS` roads, on threads for many roads.

    Parameters
    ----------
    road_class, length, track, dx
        As `iso8608_two_track`.
    """

    def __init__(self, road_class: str | float, length: float, track: float = 1.5,
                 dx: float = 0.05) -> None:
        require_positive(track, "track")
        self.lines = IsoLines(road_class, length, dx)
        """The ISO lines of each track's road."""
        self.track = float(track)
        """Wheel-path distance B [m]."""
        n = np.fft.rfftfreq(self.lines.n_int, d=dx)
        self.gamma = isotropic_coherence(n, track)
        """γ(n) on the FFT grid [-]."""
        self.mix = np.sqrt(1.0 - self.gamma**2)
        """sqrt(1 − γ²) on the FFT grid [-]."""

    @property
    def name(self) -> str:
        """The left road's name (``"iso:<class>"``), as `iso8608_two_track` builds on."""
        return self.lines.name

    @property
    def dx(self) -> float:
        """Spatial step [m]."""
        return self.lines.dx

    @property
    def distance(self) -> np.ndarray:
        """x = 0, dx, …, N·dx [m]."""
        return self.lines.distance

    def draw_phases(self, rng: np.random.Generator) -> np.ndarray:
        """One road's phases (2, n_lines): the left road's draw, then the independent one's."""
        return np.stack([self.lines.draw_phases(rng), self.lines.draw_phases(rng)])

    def draw_many(self, rngs) -> np.ndarray:
        """``np.stack([self.draw_phases(rng) for rng in rngs])``, shape (K, 2, n_lines), each
        row one ``rng.random(out=row)`` per track (as `IsoLines.draw_many`); each Generator
        must appear once."""
        rngs = list(rngs)
        out = np.empty((len(rngs), 2, self.lines.k.size))
        for row, rng in zip(out, rngs, strict=True):
            require(isinstance(rng, np.random.Generator), "rng", type(rng).__name__,
                    "a numpy.random.Generator")
            rng.random(out=row[0])
            rng.random(out=row[1])
        np.multiply(out, 2 * np.pi, out=out)
        return out

    def heights(self, phases: np.ndarray) -> np.ndarray:
        """Left and right heights of K roads at `distance`, (K, 2, N + 1) [m], from phases
        (K, 2, n_lines)."""
        phases = np.asarray(phases, dtype=np.float64)
        if phases.ndim == 2:
            phases = phases[None]
        lines = self.lines
        if phases.ndim != 3 or phases.shape[1:] != (2, lines.k.size):
            raise InputError(f"phases of shape {phases.shape}: must be (K, 2, {lines.k.size})")
        out = np.empty((phases.shape[0], 2, lines.n_int + 1))
        run = pick_kernel(phases.shape[0], _two_track_rows, _two_track_rows_threaded,
                          PARALLEL_MIN_ROADS, work=lines.n_int)
        run(phases, lines, self.gamma, self.mix, out)
        return out

    def road(self, z: np.ndarray) -> TwoTrackRoad:
        """The `TwoTrackRoad` of one road's heights (2, N + 1), named as `iso8608_two_track`
        names it."""
        x, name = self.distance, self.name
        return TwoTrackRoad(RoadProfile(x, z[0], name=f"{name}:left"),
                            RoadProfile(x, z[1], name=f"{name}:right"), name=f"{name}:two-track")


def iso8608_two_track(road_class: str | float, length: float, rng: np.random.Generator,
                      track: float = 1.5, dx: float = 0.05) -> TwoTrackRoad:
    """Left and right ISO 8608 tracks `track` metres apart with the isotropic coherence.

    Parameters
    ----------
    road_class : str or float
        Class letter A–H or G_d(n0) [m³] (`iso8608_road`).
    length : float, [m]
    rng : numpy.random.Generator
        Draws the left road's phases, then the independent road's (one
        ``rng.uniform(0, 2π, n_lines)`` each, as two `iso8608_road` calls).
    track : float, [m]
        Wheel-path distance B (the car's track width).
    dx : float, [m]
    """
    lines = TwoTrackLines(road_class, length, track, dx)
    require(isinstance(rng, np.random.Generator), "rng", type(rng).__name__,
            "a numpy.random.Generator")
    return lines.road(lines.heights(lines.draw_phases(rng))[0])
