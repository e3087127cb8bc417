"""ISO 8608 random road profiles.

Displacement PSD G_d(n) = G_d(n0)·(n/n0)^(−w) with n0 = 0.1 cycles/m, w = 2.
Classes A–H at the ISO geometric means; each class spans [G/2, 2G).

Two generators, both a sum of cosines Σ A_i cos(2π n_i x + φ_i) with uniform
random phases φ_i (Rice's method) and deterministic amplitudes: line i stands
for a frequency bin β_i and carries its power, A_i²/2 = ∫ G_d dn over β_i ∩ band
(closed form for w = 2), so the variance is the band integral of G_d and
A_i² / (2·|β_i|) = G_d(n_i) to O((Δn/n)²):

- ``method="fft"`` (default): the lines are the Fourier frequencies n_k = k/L
  of the road length L, bins [n_k − 1/(2L), n_k + 1/(2L)] (A_k ≈
  sqrt(2·G_d(n_k)/L); halved power in the two band-edge bins), summed
  exactly by one inverse real FFT, O(N log N). The road is periodic over L.
- ``method="harmonics"``: the same lines summed directly (the same road for
  the same generator state, O(N·L·bandwidth)), or, with ``n_harmonics`` given,
  that many lines at the geometric centres of log-spaced bins over the band
  (O(N·n_harmonics); for w = 2, A_i² / 2 = G_d(n_i)·Δn_i exactly).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from typing import Literal

import numba
import numpy as np

from ..common.validation import InputError, require, require_positive
from ..vehicle.threads import max_threads, pick_kernel
from .profile import RoadProfile

N0 = 0.1
"""Reference spatial frequency n0 [cycles/m]."""
WAVINESS = 2.0
"""ISO 8608 waviness w [-]."""

ISO_CLASSES: dict[str, float] = {
    c: 16e-6 * 4.0**i for i, c in enumerate("ABCDEFGH")
}
"""G_d(n0) at the ISO geometric mean of each class [m³]: A 16e-6 … H 262144e-6."""

MAX_GD_N0 = 1.0
"""Largest G_d(n0) accepted [m³]: about twice class H's upper limit (0.524 m³); beyond it a
"road" is heights of metres at every wavelength, nothing a car drives on."""

DEFAULT_BAND = (0.01, 10.0)
"""Default spatial frequency band (n_min, n_max) [cycles/m]."""

Method = Literal["fft", "harmonics"]
METHODS = ("fft", "harmonics")
"""Generator methods accepted by `iso8608_road`."""


def gd_n0_of(road_class: str | float) -> float:
    """G_d(n0) [m³] of an ISO class letter, or a number passed through.

    Raises
    ------
    InputError
        (a ValueError) for an unknown letter or a number that is not finite and > 0.
    """
    if isinstance(road_class, str):
        key = road_class.strip().upper()
        if key not in ISO_CLASSES:
            raise InputError(f"road class = {road_class!r}: must be one of "
                             f"{', '.join(ISO_CLASSES)} or a G_d(n0) in m³")
        return ISO_CLASSES[key]
    try:
        g = math.nan if isinstance(road_class, bool) else float(road_class)
    except (TypeError, ValueError, OverflowError):
        g = math.nan
    if not (0 < g <= MAX_GD_N0):
        raise InputError(f"G_d(n0) = {road_class!r}: must be a number in (0, {MAX_GD_N0:g}] "
                         f"m³ (ISO classes A–H: 16e-6 … 0.262 m³)")
    return g


def class_bounds(road_class: str) -> tuple[float, float]:
    """The class's G_d(n0) range [G/2, 2G) [m³] (ISO 8608 class limits)."""
    g = gd_n0_of(road_class)
    return g / 2.0, 2.0 * g


def psd(n: np.ndarray, gd_n0: float, waviness: float = WAVINESS) -> np.ndarray:
    """ISO 8608 displacement PSD G_d(n) [m³] at spatial frequencies n [cycles/m]."""
    return gd_n0 * (np.asarray(n, dtype=np.float64) / N0) ** (-waviness)


def harmonic_heights(x: np.ndarray, n: np.ndarray, amplitude: np.ndarray,
                     phase: np.ndarray) -> np.ndarray:
    """Sum of cosines Σ A_i cos(2π n_i x + φ_i) at distances x, in chunks to bound memory."""
    x = np.asarray(x, dtype=np.float64)
    out = np.empty_like(x)
    chunk = max(1, 2_000_000 // max(1, n.size))
    for s in range(0, x.size, chunk):
        arg = 2 * np.pi * np.outer(x[s:s + chunk], n) + phase
        out[s:s + chunk] = np.cos(arg) @ amplitude
    return out


def harmonic_heights_on_grid(dx: float, n_points: int, n: np.ndarray, amplitude: np.ndarray,
                             phase: np.ndarray) -> np.ndarray:
    """Σ A_i cos(2π n_i x_j + φ_i) at x_j = j·dx, j = 0..n_points−1, by blocks of matrix products.

    The grid is cut into blocks x_j = x_b + ξ_m; cos(θ_b + ψ_m) = cos θ_b cos ψ_m −
    sin θ_b sin ψ_m turns the sum into two matrix products, so the cost is
    ~4·n_points·n_lines flops instead of as many cosines. Same values as
    `harmonic_heights` to rounding (~1e-15 relative).
    """
    n = np.asarray(n, dtype=np.float64)
    block = max(16, int(math.isqrt(n_points)))
    n_blocks = -(-n_points // block)
    psi = 2 * np.pi * np.outer(dx * np.arange(block), n)              # (block, lines)
    theta = 2 * np.pi * np.outer(n, dx * block * np.arange(n_blocks)) + phase[:, None]
    a = amplitude[:, None]
    z = np.cos(psi) @ (a * np.cos(theta)) - np.sin(psi) @ (a * np.sin(theta))
    return z.T.reshape(-1)[:n_points]


def _check_band(band: tuple[float, float], dx: float) -> tuple[float, float]:
    nyquist = 1.0 / (2.0 * dx)
    allowed = f"(n_min, n_max) with 0 < n_min < n_max <= 1/(2·dx) = {nyquist:g} [cycles/m]"
    try:
        lo, hi = (float(b) for b in band)
    except (TypeError, ValueError):
        raise InputError(f"band = {band!r}: must be {allowed}") from None
    ok = math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi <= nyquist * (1 + 1e-12)
    require(ok, "band", band, allowed)
    return lo, hi


def _band_power(a: np.ndarray, b: np.ndarray, gd_n0: float) -> np.ndarray:
    """∫_a^b G_d(n) dn [m²] for w = 2: G_d(n0)·n0²·(1/a − 1/b)."""
    return gd_n0 * N0**2 * (1.0 / a - 1.0 / b)


def _grid_lines(n_intervals: int, dx: float, lo: float, hi: float) -> np.ndarray:
    """Fourier indices k (frequency k/(N·dx), 1 <= k <= N/2) whose bins overlap [lo, hi]."""
    k = np.arange(1, n_intervals // 2 + 1)
    f = (k - 0.5) / (n_intervals * dx), (k + 0.5) / (n_intervals * dx)
    return k[(f[1] > lo * (1 + 1e-12)) & (f[0] < hi * (1 - 1e-12))]


def iso8608_road(road_class: str | float, length: float, rng: np.random.Generator,
                 dx: float = 0.05, band: tuple[float, float] = DEFAULT_BAND,
                 method: Method = "fft", n_harmonics: int | None = None) -> RoadProfile:
    """One random ISO 8608 road profile (w = 2) from uniform random phases.

    Parameters
    ----------
    road_class : str or float
        Class letter A–H (ISO geometric mean) or G_d(n0) [m³].
    length : float, [m]
        Road length; rounded up to a whole number N of steps dx.
    rng : numpy.random.Generator
        Source of the phases (one ``rng.uniform(0, 2π, n_lines)`` call).
    dx : float, [m]
        Spatial step.
    band : (float, float), [cycles/m]
        Spatial frequencies with content, inside (0, 1/(2·dx)]. Content below
        1/(2L) (wavelengths much longer than the road) has no line on the
        Fourier grid and is left out.
    method : {"fft", "harmonics"}
        See the module docstring; without `n_harmonics` both give the same road.
    n_harmonics : int, optional
        Only with ``method="harmonics"``: number of log-spaced lines (fast,
        approximate spectrum shape) instead of the Fourier grid (exact).

    Returns
    -------
    RoadProfile
        N + 1 samples at x = 0, dx, …, N·dx, named ``"iso:<class>"``.
    """
    gd = gd_n0_of(road_class)
    require_positive(length, "length")
    require_positive(dx, "dx")
    lo, hi = _check_band(band, dx)
    require(method in METHODS, "method", method, " or ".join(repr(m) for m in METHODS))
    require(isinstance(rng, np.random.Generator), "rng", type(rng).__name__,
            "a numpy.random.Generator")
    n_int = max(2, math.ceil(length / dx - 1e-9))
    x = dx * np.arange(n_int + 1)
    label = road_class.strip().upper() if isinstance(road_class, str) else f"{gd:g}"
    name = f"iso:{label}"

    if n_harmonics is not None:
        require(method == "harmonics", "n_harmonics", n_harmonics,
                "None unless method = 'harmonics'")
        require(isinstance(n_harmonics, (int, np.integer)) and n_harmonics >= 1,
                "n_harmonics", n_harmonics, "an integer >= 1")
        edges = np.geomspace(lo, hi, int(n_harmonics) + 1)
        n = np.sqrt(edges[:-1] * edges[1:])
        amplitude = np.sqrt(2.0 * _band_power(edges[:-1], edges[1:], gd))
        phase = rng.uniform(0.0, 2 * np.pi, n.size)
        return RoadProfile(x, harmonic_heights_on_grid(dx, x.size, n, amplitude, phase), name)

    k = _grid_lines(n_int, dx, lo, hi)
    require(k.size > 0, "band", band,
            f"to reach above 1/(2·length) = {0.5 / (n_int * dx):g} cycles/m")
    n = k / (n_int * dx)
    half = 0.5 / (n_int * dx)
    amplitude = np.sqrt(2.0 * _band_power(np.maximum(n - half, lo), np.minimum(n + half, hi), gd))
    phase = rng.uniform(0.0, 2 * np.pi, n.size)
    if method == "harmonics":
        return RoadProfile(x, harmonic_heights_on_grid(dx, x.size, n, amplitude, phase), name)

    z = np.empty((1, n_int + 1))
    _fft_heights(phase[None, :], k, amplitude, n_int, z)
    return RoadProfile(x, z[0], name)


PHASE_ERROR = 3.0e-7
"""Largest difference between a line's phase in the road and the drawn φ [rad] (`_unit_phasors`)."""


def _unit_phasors(phases: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos φ, sin φ) of phases [rad], float64, of modulus 1 to rounding.

    Evaluated in float32 (numpy's vectorised float32 sine and cosine run some 30 times its
    float64 ones, which dominated a reset of 4096 ISO envs) and scaled back to modulus 1 in
    float64: the line's amplitude is exact and its phase within `PHASE_ERROR` of φ (the
    float32 rounding of φ), so a road's heights differ from the float64 construction by at
    most PHASE_ERROR·Σ A_k and its variance is unchanged. `_fft_heights` does the same in
    one pass (`_fill_spectrum`), to the bit.
    """
    p = phases.astype(np.float32)
    c, s = np.cos(p).astype(np.float64), np.sin(p).astype(np.float64)
    r = np.sqrt(c * c + s * s)
    return c / r, s / r


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _fill_spectrum(c, s, scale, k0, nyquist, spectrum):  # pragma: no cover - compiled
    """spectrum[j, k0 + i] = scale_i·e^{iφ} from the float32 cos φ, sin φ (j, i), scaled
    back to modulus 1 in float64 as `_unit_phasors` (the same operations, the same bits);
    the last line, if `nyquist` > 0, the real nyquist·cos φ (N·A of the Nyquist line).

    Per row the real and imaginary parts go to a planar buffer first (that loop
    vectorises: numpy's error model, r > 0 always), then into the complex row.
    """
    rows, lines = c.shape
    buf = np.empty((2, lines))
    for j in range(rows):
        for i in range(lines):
            cf = np.float64(c[j, i])
            sf = np.float64(s[j, i])
            r = np.sqrt(cf * cf + sf * sf)
            buf[0, i] = scale[i] * (cf / r)
            buf[1, i] = scale[i] * (sf / r)
        for i in range(lines):
            spectrum[j, k0 + i] = complex(buf[0, i], buf[1, i])
        if nyquist > 0.0:
            cf = np.float64(c[j, lines - 1])
            sf = np.float64(s[j, lines - 1])
            r = np.sqrt(cf * cf + sf * sf)
            spectrum[j, k0 + lines - 1] = complex(nyquist * (cf / r), 0.0)


def _fft_rows(phases: np.ndarray, k: np.ndarray, amplitude: np.ndarray, n_int: int,
              out: np.ndarray) -> None:
    """`_fft_heights` of some rows on the calling thread, `BATCH_ROWS` at a time."""
    scale = 0.5 * n_int * amplitude
    k0, k1 = int(k[0]), int(k[-1]) + 1
    nyquist = float(n_int * amplitude[-1]) if n_int % 2 == 0 and k1 - 1 == n_int // 2 else 0.0
    spectrum = np.empty((min(BATCH_ROWS, phases.shape[0]), n_int // 2 + 1),
                        dtype=np.complex128)
    spectrum[:, :k0] = 0.0
    spectrum[:, k1:] = 0.0
    for s in range(0, phases.shape[0], BATCH_ROWS):
        p = phases[s:s + BATCH_ROWS].astype(np.float32)
        spec = spectrum[:p.shape[0]]
        _fill_spectrum(np.cos(p), np.sin(p), scale, k0, nyquist, spec)
        rows = out[s:s + p.shape[0]]
        np.fft.irfft(spec, n=n_int, axis=1, out=rows[:, :n_int])
        rows[:, n_int] = rows[:, 0]


_pool: dict[tuple[int, int], ThreadPoolExecutor] = {}
"""The thread pools of `run_row_slices`, by (process id, size), made on first use (a forked
child has none of its parent's threads, so it makes its own)."""


def run_row_slices(fn, rows: int, sliced: tuple, *args) -> None:
    """``fn(*(a[i:j] for a in sliced), *args)`` for `max_threads` slices i:j of `rows` rows
    at once on Python threads (numpy's sine, cosine and FFT and the numba kernels here
    release the GIL): each row's numbers are those of one call over all rows."""
    threads = max_threads()
    key = (os.getpid(), threads)
    pool = _pool.get(key)
    if pool is None:
        pool = _pool[key] = ThreadPoolExecutor(threads, thread_name_prefix="iso-fft")
    edges = np.linspace(0, rows, threads + 1).astype(int)
    jobs = [pool.submit(fn, *(x[a:b] for x in sliced), *args)
            for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a]
    for job in jobs:
        job.result()


def _fft_rows_threaded(phases: np.ndarray, k: np.ndarray, amplitude: np.ndarray, n_int: int,
                       out: np.ndarray) -> None:
    """`_fft_rows` with the rows split over `max_threads` Python threads; the same numbers."""
    run_row_slices(lambda p, o: _fft_rows(p, k, amplitude, n_int, o), phases.shape[0],
                   (phases, out))


PARALLEL_MIN_ROADS = 512
"""Roads from which `_fft_heights` may split them over threads (`vehicle.threads` policy)."""


def _fft_heights(phases: np.ndarray, k: np.ndarray, amplitude: np.ndarray, n_int: int,
                 out: np.ndarray) -> None:
    """Heights of roads with line phases (K, lines) on the Fourier lines k (consecutive) with
    amplitudes A_k, into out (K, N + 1) [m]: the one construction of the ``fft`` roads.

    Line k carries ½·N·A_k·e^{iφ_k} of the one-sided spectrum (e^{iφ} as `_unit_phasors`),
    a Nyquist line N/2 the real N·A·cos φ (cos(πj + φ) = cos φ·(−1)^j); one inverse real
    FFT per `BATCH_ROWS` roads, written in place; the last sample repeats the first (the
    road is periodic over its length). From `PARALLEL_MIN_ROADS` roads on, the rows go to
    threads when the `vehicle.threads` policy finds that faster (each row's numbers are the
    same either way).
    """
    run = pick_kernel(phases.shape[0], _fft_rows, _fft_rows_threaded, PARALLEL_MIN_ROADS,
                      work=n_int)
    run(phases, k, amplitude, n_int, out)


BATCH_ROWS = 256
"""Roads transformed per inverse FFT call in `IsoLines.heights` (bounds the complex spectrum
held at once to BATCH_ROWS·(N/2 + 1)·16 bytes)."""


class IsoLines:
    """The Fourier lines of ISO roads of one class, length, step and band: K roads at once.

    ``lines.heights(np.stack([lines.draw_phases(rng) for rng in rngs]))`` gives, row by row,
    exactly the heights of ``iso8608_road(road_class, length, rng, dx, band)`` for each
    Generator (the same one phase draw per road, the same spectrum, one batched inverse
    FFT instead of K; tests/test_roads_iso8608_batch.py checks equality to the bit). The
    draw and the transform are separate so that a caller can draw each road's phases in
    the order its Generator serves other draws (`envs.episode_roads`).

    Parameters
    ----------
    road_class, length, dx, band
        As `iso8608_road` (its ``method="fft"``).
    """

    def __init__(self, road_class: str | float, length: float, dx: float = 0.05,
                 band: tuple[float, float] = DEFAULT_BAND) -> None:
        gd = gd_n0_of(road_class)
        require_positive(length, "length")
        require_positive(dx, "dx")
        lo, hi = _check_band(band, dx)
        self.n_int = max(2, math.ceil(length / dx - 1e-9))
        """Intervals N of the road (N + 1 samples) [-]."""
        self.dx = float(dx)
        label = road_class.strip().upper() if isinstance(road_class, str) else f"{gd:g}"
        self.name = f"iso:{label}"
        """The roads' name, as `iso8608_road` gives it."""
        k = _grid_lines(self.n_int, dx, lo, hi)
        require(k.size > 0, "band", band,
                f"to reach above 1/(2·length) = {0.5 / (self.n_int * dx):g} cycles/m")
        n = k / (self.n_int * dx)
        half = 0.5 / (self.n_int * dx)
        self.k = k
        """Fourier indices of the lines [-]."""
        self.amplitude = np.sqrt(2.0 * _band_power(np.maximum(n - half, lo),
                                                   np.minimum(n + half, hi), gd))
        """Line amplitudes A_k [m]."""

    @property
    def distance(self) -> np.ndarray:
        """x = 0, dx, …, N·dx [m]."""
        return self.dx * np.arange(self.n_int + 1)

    def draw_phases(self, rng: np.random.Generator) -> np.ndarray:
        """One road's phases: one ``rng.uniform(0, 2π, n_lines)`` call, as `iso8608_road`."""
        require(isinstance(rng, np.random.Generator), "rng", type(rng).__name__,
                "a numpy.random.Generator")
        return rng.uniform(0.0, 2 * np.pi, self.k.size)

    def draw_many(self, rngs) -> np.ndarray:
        """``np.stack([self.draw_phases(rng) for rng in rngs])`` in one array, shape
        (K, n_lines): each row one ``rng.random(out=row)``, then all scaled by 2π at once
        (numpy's ``uniform(0, 2π)`` is 0 + 2π·``random()``: the same draws, the same numbers
        to the bit, without a array per road). Each Generator must appear once (a shared
        one would serve its roads in this order, not interleaved with its other draws)."""
        rngs = list(rngs)
        out = np.empty((len(rngs), self.k.size))
        for row, rng in zip(out, rngs, strict=True):
            require(isinstance(rng, np.random.Generator), "rng", type(rng).__name__,
                    "a numpy.random.Generator")
            rng.random(out=row)
        np.multiply(out, 2 * np.pi, out=out)
        return out

    def heights(self, phases: np.ndarray) -> np.ndarray:
        """Heights of K roads at `distance`, shape (K, N + 1) [m], from phases (K, n_lines)."""
        phases = np.atleast_2d(np.asarray(phases, dtype=np.float64))
        require(phases.ndim == 2 and phases.shape[1] == self.k.size, "phases",
                f"shape {phases.shape}", f"(K, {self.k.size})")
        out = np.empty((phases.shape[0], self.n_int + 1))
        _fft_heights(phases, self.k, self.amplitude, self.n_int, out)
        return out

    def roads(self, phases: np.ndarray) -> list[RoadProfile]:
        """K `RoadProfile`s from phases (K, n_lines), sharing one distance array."""
        x = self.distance
        return [RoadProfile(x, z, self.name) for z in self.heights(phases)]


def iso8608_roads(road_class: str | float, length: float, rngs, dx: float = 0.05,
                  band: tuple[float, float] = DEFAULT_BAND) -> list[RoadProfile]:
    """``[iso8608_road(road_class, length, rng, dx, band) for rng in rngs]``, batched
    (`IsoLines`): the same roads, about ten times faster for many roads."""
    lines = IsoLines(road_class, length, dx, band)
    rngs = list(rngs)
    if not rngs:
        return []
    return lines.roads(np.stack([lines.draw_phases(rng) for rng in rngs]))
