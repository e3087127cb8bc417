"""ISO 8608 generators and the G_d(n0) fit, against the ISO formula and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from suspensionlab.common.validation import InputError
from suspensionlab.roads import (
    DEFAULT_BAND,
    ISO_CLASSES,
    N0,
    RoadProfile,
    class_bounds,
    class_of_gd_n0,
    fit_gd_n0,
    gd_n0_of,
    harmonic_heights,
    harmonic_heights_on_grid,
    iso8608_road,
    iso_class,
    psd,
)
from suspensionlab.roads.iso8608 import PHASE_ERROR, IsoLines

LETTERS = "ABCDEFGH"
ROADS_PER_CLASS = 20
ROAD_LENGTH = 1000.0          # [m]
N_HARMONICS = 200             # log-spaced lines for the harmonic generator in the class test


def test_class_table_is_iso_geometric_means():
    # ISO 8608 Table: G_d(n0) geometric means 16, 64, ..., 262144 ×1e-6 m³ at n0 = 0.1
    expected = [16, 64, 256, 1024, 4096, 16384, 65536, 262144]
    assert list(ISO_CLASSES) == list(LETTERS)
    np.testing.assert_allclose([ISO_CLASSES[c] * 1e6 for c in LETTERS], expected, rtol=1e-12)
    assert N0 == 0.1
    assert class_bounds("C") == pytest.approx((128e-6, 512e-6), rel=1e-12)
    # the class ranges tile the axis: upper bound of one = lower bound of the next
    for a, b in zip(LETTERS, LETTERS[1:], strict=False):
        assert class_bounds(a)[1] == pytest.approx(class_bounds(b)[0], rel=1e-12)


def test_psd_formula():
    assert psd(np.array([0.1]), 4096e-6)[0] == pytest.approx(4096e-6, rel=1e-12)
    assert psd(np.array([1.0]), 4096e-6)[0] == pytest.approx(40.96e-6, rel=1e-12)


def test_class_of_gd_n0_edges_and_clamping():
    assert class_of_gd_n0(ISO_CLASSES["D"]) == "D"
    assert class_of_gd_n0(2 * ISO_CLASSES["D"] * (1 - 1e-9)) == "D"
    assert class_of_gd_n0(2 * ISO_CLASSES["D"]) == "E"
    assert class_of_gd_n0(1e-9) == "A"
    assert class_of_gd_n0(1.0) == "H"


@pytest.mark.parametrize("bad", ["Z", "", -1.0, 0.0, float("nan"), float("inf")])
def test_gd_n0_of_rejects(bad):
    with pytest.raises(ValueError, match="must be"):
        gd_n0_of(bad)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"length": 0.0}, "length"),
    ({"length": -5.0}, "length"),
    ({"dx": 0.0}, "dx"),
    ({"band": (0.0, 5.0)}, "band"),
    ({"band": (5.0, 1.0)}, "band"),
    ({"band": (0.01, 20.0)}, "band"),          # above 1/(2 dx) = 10 cycles/m at dx = 0.05
    ({"band": (0.01,)}, "band"),
    ({"method": "spline"}, "method"),
    ({"n_harmonics": 10}, "n_harmonics"),      # only with method="harmonics"
    ({"method": "harmonics", "n_harmonics": 0}, "n_harmonics"),
    ({"rng": 0}, "rng"),
    ({"length": 1.0, "band": (0.01, 0.5)}, "band"),   # no multiple of 1/L in the band
])
def test_iso8608_road_validation(kwargs, field):
    args = {"road_class": "C", "length": 100.0, "rng": np.random.default_rng(0)} | kwargs
    with pytest.raises(InputError, match=rf"^{field} = .*must be"):
        iso8608_road(**args)


def test_profile_grid_and_name():
    r = iso8608_road("c", 100.0, np.random.default_rng(0), dx=0.05)
    assert r.name == "iso:C"
    assert r.distance.size == 2001
    np.testing.assert_allclose(np.diff(r.distance), 0.05, rtol=1e-12)
    assert r.length == pytest.approx(100.0, rel=1e-12)
    assert iso8608_road(3e-4, 10.0, np.random.default_rng(0)).name == "iso:0.0003"


def test_same_seed_same_road_different_seed_different_road():
    a = iso8608_road("D", 200.0, np.random.default_rng(7))
    b = iso8608_road("D", 200.0, np.random.default_rng(7))
    c = iso8608_road("D", 200.0, np.random.default_rng(8))
    np.testing.assert_array_equal(a.height, b.height)
    assert np.abs(a.height - c.height).max() > 1e-3


@pytest.mark.parametrize("length", [200.0, 200.03])    # even and odd number of intervals
def test_fft_equals_direct_harmonic_sum(length):
    """FFT road = Σ A_k cos(2π k x/L + φ_k), A_k²/2 = ∫ G_d over [n_k ∓ 1/(2L)] ∩ band."""
    dx = 0.05
    fft = iso8608_road("E", length, np.random.default_rng(3), dx=dx, method="fft")
    direct = iso8608_road("E", length, np.random.default_rng(3), dx=dx, method="harmonics")
    # the FFT's lines have their phases within PHASE_ERROR of the drawn ones (float32 phasors)
    lines = IsoLines("E", length, dx)
    bound = PHASE_ERROR * lines.amplitude.sum()
    np.testing.assert_allclose(fft.height, direct.height, rtol=0, atol=bound)
    assert np.abs(fft.height - direct.height).max() > 1e-3 * bound      # the bound is tight
    # independent reference, phases from an identically seeded generator
    n_int = fft.distance.size - 1
    L = n_int * dx
    n = np.arange(1, n_int // 2 + 1) / L
    n = n[(n + 0.5 / L > 0.01) & (n - 0.5 / L < 10.0)]
    a, b = np.maximum(n - 0.5 / L, 0.01), np.minimum(n + 0.5 / L, 10.0)
    power = np.array([quad(lambda f: psd(f, ISO_CLASSES["E"]), lo, hi, epsrel=1e-12)[0]
                      for lo, hi in zip(a, b, strict=True)])
    phase = np.random.default_rng(3).uniform(0, 2 * np.pi, n.size)
    ref = harmonic_heights(fft.distance, n, np.sqrt(2 * power), phase)
    np.testing.assert_allclose(fft.height, ref, rtol=0, atol=bound + 1e-11)
    # interior lines: A_k ≈ sqrt(2 G_d(n_k)/L) to 0.5 %
    inner = (n > 0.05) & (n < 9.99)
    np.testing.assert_allclose(power[inner], psd(n[inner], ISO_CLASSES["E"]) / L, rtol=5e-3)


@pytest.mark.parametrize("method", ["fft", "harmonics"])
@pytest.mark.parametrize("length", [50.0, 1000.0, 1000.03])
def test_road_variance_is_band_integral(method, length):
    """Parseval: the variance over one period is ∫ G_d dn over the band, to rounding."""
    r = iso8608_road("C", length, np.random.default_rng(1), dx=0.05, band=(0.01, 9.0),
                     method=method)
    expected = ISO_CLASSES["C"] * N0**2 * (1 / 0.01 - 1 / 9.0)
    assert np.var(r.height[:-1]) == pytest.approx(expected, rel=1e-10)


def test_grid_sum_matches_plain_sum():
    # both sums round the phase 2π n x (up to 4e4 rad here) to ~1e-11 rad: compare to 5e-12 m
    rng = np.random.default_rng(5)
    n = rng.uniform(0.01, 10, 57)
    amp = rng.uniform(0, 0.01, 57)
    ph = rng.uniform(0, 2 * np.pi, 57)
    x = 0.05 * np.arange(12345)
    np.testing.assert_allclose(harmonic_heights_on_grid(0.05, x.size, n, amp, ph),
                               harmonic_heights(x, n, amp, ph), rtol=0, atol=5e-12)


def test_log_harmonics_are_geometric_centres_with_psd_amplitudes():
    """n_harmonics lines at sqrt(e_i e_(i+1)) of log-spaced edges, A = sqrt(2 G_d(n_i) Δn_i)."""
    r = iso8608_road("B", 500.0, np.random.default_rng(2), method="harmonics", n_harmonics=50)
    edges = np.geomspace(0.01, 10.0, 51)
    n = np.sqrt(edges[:-1] * edges[1:])
    amp = np.sqrt(2 * ISO_CLASSES["B"] * (n / 0.1) ** -2 * np.diff(edges))
    phase = np.random.default_rng(2).uniform(0, 2 * np.pi, 50)
    ref = harmonic_heights(r.distance, n, amp, phase)
    np.testing.assert_allclose(r.height, ref, rtol=0, atol=1e-12)


def test_fit_of_a_single_sine_matches_closed_form():
    """Fit of a·sin(2π n1 x): variance a²/2 at n1, so mean(G·(n/n0)²) ≈ (a²/2)(n1/n0)²/B."""
    dx, a, n1 = 0.05, 0.002, 1.0
    x = dx * np.arange(40000)
    z = a * np.sin(2 * np.pi * n1 * x)
    expected = 0.5 * a**2 * (n1 / N0) ** 2 / (DEFAULT_BAND[1] - DEFAULT_BAND[0])
    assert fit_gd_n0(z, dx=dx) == pytest.approx(expected, rel=0.02)


def test_fit_resamples_a_non_uniform_profile():
    r = iso8608_road("D", 1000.0, np.random.default_rng(4), dx=0.05)
    keep = np.sort(np.r_[0, np.random.default_rng(0).choice(np.arange(1, 20000), 15000,
                                                              replace=False), 20000])
    uneven = RoadProfile(r.distance[keep], r.height[keep])
    assert fit_gd_n0(uneven, band=(0.01, 2.0)) == pytest.approx(fit_gd_n0(r, band=(0.01, 2.0)),
                                                               rel=0.05)


def test_fit_validation():
    with pytest.raises(InputError, match="^dx = None"):
        fit_gd_n0(np.zeros(100))
    with pytest.raises(InputError, match="^band = "):
        fit_gd_n0(np.ones(100), dx=0.05, band=(2.0, 1.0))
    with pytest.raises(InputError, match="^heights = "):
        fit_gd_n0(np.array([0.0, np.nan] * 10), dx=0.05)


@pytest.mark.parametrize(("method", "n_harmonics"), [("fft", None), ("harmonics", N_HARMONICS)])
@pytest.mark.parametrize("letter", list(LETTERS))
def test_fit_recovers_every_class(letter, method, n_harmonics):
    """20 seeded 1 km roads per class: mean fit within 10 % (the issue's tolerance), each road's
    class recovered. Measured error is below 0.2 %, so a 3 % bound is asserted as well."""
    target = ISO_CLASSES[letter]
    fits = []
    for i in range(ROADS_PER_CLASS):
        rng = np.random.default_rng([LETTERS.index(letter), i])
        road = iso8608_road(letter, ROAD_LENGTH, rng, dx=0.05, method=method,
                            n_harmonics=n_harmonics)
        fits.append(fit_gd_n0(road))
        assert iso_class(road) == letter
    rel = np.mean(fits) / target - 1
    assert abs(rel) < 0.10
    assert abs(rel) < 0.03
