"""The seed's road preset and scenarios, exactly as the authors' code builds them.

How it differs from ISO 8608 (docs/paper.md):

- the class table holds each class's *upper bound* G_d(n0) (class E is
  8192e-6 m³, ISO's geometric mean is 4096e-6) and stops at F;
- 500 harmonics with frequencies *linearly* spaced over 0.0078–40 cycles/m,
  amplitude sqrt(G_d(n0)·(n/n0)^−2 · 2·Δn) with Δn = (n_max − n_min)/500;
- 10 m of road at dx = 0.01 m read once per 0.01 s control step, i.e. an
  implied speed of 1 m/s, so the 40 cycles/m content reaches the car at 40 Hz:
  below the 50 Hz Nyquist frequency of the 100 Hz control rate, but held
  step-wise (a zero-order hold, one road sample per step).

We evaluate the same harmonic sum one sample further (x = 10.00 m) so that the
observation after the last of the 1000 steps has a road height.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..common.blas import one_blas_thread
from ..common.validation import InputError
from .paper_grid import PAPER_DT, PAPER_DX, PAPER_SPEED, PAPER_STEPS
from .profile import RoadProfile

PAPER_CLASSES: dict[str, float] = {c: 32e-6 * 4.0**i for i, c in enumerate("ABCDEF")}
"""The authors' class table, each class's upper bound G_d(n0) [m³]: A 32e-6 … F 32768e-6."""
PAPER_N_HARMONICS = 500
"""Number of cosines in the authors' generator."""
PAPER_BAND = (0.0078, 40.0)
"""Spatial frequency band of the authors' generator [cycles/m]."""
HUMP_HEIGHT = 0.09
"""Height of the seed's speed hump [m]."""
HUMP_DURATION = 0.5
"""Time the seed's hump takes to cross [s]."""
MULTIHUMP_STARTS = (1.0, 2.0, 3.0, 4.0, 5.0)
"""Start times of the five humps of the multi-hump scenario [s] (docs/paper.md)."""


def paper_iso_road(road_class: str, rng: np.random.Generator) -> RoadProfile:
    """One random road from the authors' generator (class A–F at the upper bounds).

    Parameters
    ----------
    road_class : str
        Letter A–F of the authors' table `PAPER_CLASSES`.
    rng : numpy.random.Generator
        The phases are one ``rng.uniform(0, 2π, 500)`` call, lowest frequency first.

    Returns
    -------
    RoadProfile
        1001 samples at x = 0, 0.01, …, 10 m, named ``"paper:<class>"``.
    """
    key = paper_class_key(road_class)
    heights = paper_iso_heights(key, draw_paper_phases(rng))[0]
    return RoadProfile(paper_distances(), heights, name=f"paper:{key}")


def paper_class_key(road_class: str) -> str:
    """The class letter A–F of the authors' table, validated."""
    key = str(road_class).strip().upper()
    if key not in PAPER_CLASSES:
        raise InputError(f"paper road class = {road_class!r}: must be one of "
                         f"{', '.join(PAPER_CLASSES)}")
    return key


@lru_cache(maxsize=1)
def _paper_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Distances x (1001,), cos and sin of 2π n_i x_j (500, 1001), and (n/n0)^−2·2Δn (500,)."""
    from .iso8608 import N0  # here: importing this module needs no numba

    n_min, n_max = PAPER_BAND
    n = np.linspace(n_min, n_max, PAPER_N_HARMONICS)
    dn = (n_max - n_min) / PAPER_N_HARMONICS
    x = PAPER_DX * np.arange(PAPER_STEPS + 1)
    arg = 2 * np.pi * np.outer(x, n)
    shape = (n / N0) ** -2 * 2 * dn
    return x, np.ascontiguousarray(np.cos(arg).T), np.ascontiguousarray(np.sin(arg).T), shape


def paper_distances() -> np.ndarray:
    """Distances of the paper roads' samples, x = 0, 0.01, …, 10 m (a copy) [m]."""
    return _paper_tables()[0].copy()


def draw_paper_phases(rng: np.random.Generator) -> np.ndarray:
    """The 500 phases of one road: one ``rng.uniform(0, 2π, 500)`` call [rad]."""
    return rng.uniform(0.0, 2 * np.pi, PAPER_N_HARMONICS)


def paper_iso_heights(road_class: str, phases: np.ndarray) -> np.ndarray:
    """Heights of K roads of one class at x = 0, 0.01, …, 10 m, shape (K, 1001) [m].

    A_i·cos(2π n_i x + φ_i) = A_i cos φ_i · cos(2π n_i x) − A_i sin φ_i · sin(2π n_i x):
    the cosine and sine tables are shared by every road, so K roads cost two
    (K, 500) × (500, 1001) matrix products, on one BLAS thread (`common.blas`): OpenBLAS's
    split of a product between threads changes its last bits (up to 4e-16 m here), so the
    heights would depend on the number of cores, and its threads cost 40 times the work on
    a shared machine.

    Parameters
    ----------
    road_class : str
        A–F, the authors' class table.
    phases : ndarray, shape (K, 500) or (500,), [rad]
        One `draw_paper_phases` row per road.
    """
    _, cos_t, sin_t, shape = _paper_tables()
    amplitude = np.sqrt(PAPER_CLASSES[paper_class_key(road_class)] * shape)
    phases = np.atleast_2d(phases)
    with one_blas_thread():
        return (amplitude * np.cos(phases)) @ cos_t - (amplitude * np.sin(phases)) @ sin_t


def hump_height(t: np.ndarray, start: float, height: float = HUMP_HEIGHT,
                duration: float = HUMP_DURATION) -> np.ndarray:
    """The seed's parabolic hump: −16·h·τ² + 8·h·τ for τ = t − start in [0, 0.5] s, else 0.

    Written for the seed's duration of 0.5 s; other durations scale τ so the
    parabola still peaks at h mid-way.
    """
    tau = (np.asarray(t, dtype=np.float64) - start) * (HUMP_DURATION / duration)
    inside = (tau >= 0) & (tau <= HUMP_DURATION)
    return np.where(inside, -16 * height * tau**2 + 8 * height * tau, 0.0)


def paper_hump_road(starts: tuple[float, ...] = (1.0,), height: float = HUMP_HEIGHT
                    ) -> RoadProfile:
    """The seed's single hump (starts=(1.0,)) or multi-hump road, on the paper's 1 m/s grid."""
    t = PAPER_DT * np.arange(PAPER_STEPS + 1)
    z = sum(hump_height(t, s, height) for s in starts)
    name = "hump" if len(starts) == 1 else "multihump"
    return RoadProfile(PAPER_SPEED * t, z, name=name)


SEED_TABLE_II: dict[str, dict[str, float]] = {
    "hump": {"mean_abs_v_b": -44.40, "q3_abs_v_b": -60.76,
             "mean_abs_a_b": -43.67, "q3_abs_a_b": -69.82},
    "multihump": {"mean_abs_v_b": -48.12, "q3_abs_v_b": -48.59,
                  "mean_abs_a_b": -57.08, "q3_abs_a_b": -45.08},
    "iso_E": {"mean_abs_v_b": -43.58, "q3_abs_v_b": -45.06,
              "mean_abs_a_b": -17.22, "q3_abs_a_b": -18.62},
}
"""The seed's Table II [% change vs passive], by paper scenario and metric."""
