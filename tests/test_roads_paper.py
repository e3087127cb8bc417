"""The seed's road preset, recomputed independently from the authors' recipe (docs/paper.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.roads import (
    HUMP_HEIGHT,
    MULTIHUMP_STARTS,
    PAPER_CLASSES,
    PAPER_DT,
    PAPER_SPEED,
    PAPER_STEPS,
    hump_height,
    paper_hump_road,
    paper_iso_road,
)


def test_constants():
    assert PAPER_DT == 0.01 and PAPER_STEPS == 1000 and PAPER_SPEED == pytest.approx(1.0)
    assert HUMP_HEIGHT == 0.09
    assert MULTIHUMP_STARTS == (1.0, 2.0, 3.0, 4.0, 5.0)
    # the authors' table: upper class bounds, A..F, E = 8192e-6 m³
    assert list(PAPER_CLASSES) == list("ABCDEF")
    np.testing.assert_allclose([PAPER_CLASSES[c] for c in "ABCDEF"],
                               [32e-6, 128e-6, 512e-6, 2048e-6, 8192e-6, 32768e-6], rtol=1e-12)


@pytest.mark.parametrize(("letter", "seed"), [("E", 0), ("E", 12345), ("A", 1), ("F", 2)])
def test_paper_iso_road_reproduces_the_authors_sum(letter, seed):
    road = paper_iso_road(letter, np.random.default_rng(seed))
    phases = np.random.default_rng(seed).uniform(0.0, 2 * np.pi, 500)
    gd = {"A": 32e-6, "E": 8192e-6, "F": 32768e-6}[letter]
    n = np.linspace(0.0078, 40.0, 500)
    x = 0.01 * np.arange(1001)                     # 10 m at dx = 0.01, plus one end sample
    ref = np.zeros_like(x)
    for n_i, phi in zip(n, phases, strict=True):  # plain loop, one cosine at a time
        amp = math.sqrt(gd * (n_i / 0.1) ** -2 * 2 * (40.0 - 0.0078) / 500)
        ref += amp * np.cos(2 * math.pi * n_i * x + phi)
    np.testing.assert_allclose(road.distance, x, rtol=0, atol=1e-15)
    np.testing.assert_allclose(road.height, ref, rtol=0, atol=1e-12)
    assert road.name == f"paper:{letter}"


def test_paper_iso_road_rejects_classes_outside_the_authors_table():
    for bad in ("G", "H", "Z"):
        with pytest.raises(InputError, match="must be one of A, B, C, D, E, F"):
            paper_iso_road(bad, np.random.default_rng(0))


def test_single_hump_closed_form():
    r = paper_hump_road()
    t = r.distance / PAPER_SPEED                   # 1 m/s: distance [m] = time [s]
    assert r.name == "hump" and r.distance.size == PAPER_STEPS + 1
    k_peak = int(np.argmax(r.height))
    assert t[k_peak] == pytest.approx(1.25, abs=1e-12)
    assert r.height[k_peak] == pytest.approx(0.09, abs=1e-15)
    outside = (t < 1.0 - 1e-9) | (t > 1.5 + 1e-9)
    assert np.all(r.height[outside] == 0.0)
    inside = ~outside
    tau = t[inside] - 1.0
    np.testing.assert_allclose(r.height[inside], -16 * 0.09 * tau**2 + 8 * 0.09 * tau,
                               rtol=0, atol=1e-15)
    # samples read by the car at the 0.01 s steps
    np.testing.assert_allclose(r.sample(1.0, 0.01, 1001)[[100, 110, 125, 140, 150]],
                               [0.0, 0.0576, 0.09, 0.0576, 0.0], atol=1e-12)


def test_multihump_five_humps():
    r = paper_hump_road(MULTIHUMP_STARTS)
    t = r.distance
    assert r.name == "multihump"
    positive = r.height > 1e-12
    starts = np.flatnonzero(positive[1:] & ~positive[:-1]) + 1
    assert starts.size == 5
    np.testing.assert_allclose(t[starts], [1.01, 2.01, 3.01, 4.01, 5.01], atol=1e-9)
    for s in MULTIHUMP_STARTS:
        k = int(round((s + 0.25) / 0.01))
        assert r.height[k] == pytest.approx(0.09, abs=1e-15)
    assert np.all(r.height[t > 5.5 + 1e-9] == 0.0)
    single = sum(hump_height(t, s) for s in MULTIHUMP_STARTS)
    np.testing.assert_allclose(r.height, single, atol=0)


def test_hump_height_other_duration_peaks_midway():
    t = np.array([2.0, 2.5, 3.0, 3.5])
    np.testing.assert_allclose(hump_height(t, 2.0, 0.1, duration=1.0), [0, 0.1, 0, 0], atol=1e-15)


def test_paper_roads_do_not_depend_on_the_blas_thread_count():
    # OpenBLAS splits a product between its threads and the split changes the last bits; the
    # generator runs on one thread (common.blas), so any outer limit gives the same heights.
    from threadpoolctl import threadpool_limits

    from suspensionlab.roads.seeds import evaluation_seeds

    heights = {}
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            heights[threads] = np.stack([paper_iso_road("E", np.random.default_rng(s)).height
                                         for s in evaluation_seeds(20)])
    np.testing.assert_array_equal(heights[1], heights[2])
