"""ISO 2631-1: Wk magnitudes, offline and digital weighting, VDV, the comfort scale."""

from __future__ import annotations

import numpy as np
import pytest

from suspensionlab.evaluation.comfort import comfort_category, vdv, weighted_rms
from suspensionlab.rollout.iso2631 import wk_filter, wk_response, wk_weight

# Published |Wk| (ISO 2631-1:1997 Table 3 / ISO 8041): tolerance 2 %.
PUBLISHED = [(1.0, 0.4825), (6.3, 1.054), (31.5, 0.405)]


@pytest.mark.parametrize("f, magnitude", PUBLISHED)
def test_wk_analog_magnitude_matches_published(f, magnitude):
    assert abs(wk_response(np.array([f]))[0]) == pytest.approx(magnitude, rel=0.02)


def _sine(f, amplitude, fs, duration):
    t = np.arange(int(round(duration * fs))) / fs
    return t, amplitude * np.sin(2 * np.pi * f * t)


@pytest.mark.parametrize("f, magnitude", PUBLISHED)
def test_offline_weighting_of_a_sine_has_rms_wk_times_amplitude_over_root2(f, magnitude):
    # At the control rate (100 Hz); 40 s, the first 10 s (0.4 Hz high-pass transient) dropped.
    # Reference |Wk(f)|·A/√2 with |Wk(f)| the published value: within 2 % (the published
    # values are rounded); against the exact analog |Wk(f)| within 1e-4.
    t, a = _sine(f, 1.7, 100.0, 40.0)
    a_w = wk_weight(a, 100.0)[t >= 10.0]
    rms = np.sqrt(np.mean(a_w**2))
    assert rms == pytest.approx(magnitude * 1.7 / np.sqrt(2), rel=0.02)
    assert rms == pytest.approx(abs(wk_response(np.array([f]))[0]) * 1.7 / np.sqrt(2), rel=1e-4)


@pytest.mark.parametrize("f", [1.0, 6.3, 31.5])
def test_digital_filter_matches_wk_at_1khz(f):
    t, a = _sine(f, 2.0, 1000.0, 20.0)
    a_w = wk_filter(a, 1000.0)[t >= 10.0]
    ref = abs(wk_response(np.array([f]))[0]) * 2.0 / np.sqrt(2)
    assert np.sqrt(np.mean(a_w**2)) == pytest.approx(ref, rel=0.01)


def test_offline_weighting_is_batched_along_axis_and_zero_for_zero():
    _, a = _sine(2.0, 1.0, 100.0, 10.0)
    batch = np.stack([a, 2 * a, np.zeros_like(a)])
    out = wk_weight(batch, 100.0)
    np.testing.assert_allclose(out[1], 2 * out[0], rtol=0, atol=1e-12)
    assert np.all(out[2] == 0)
    np.testing.assert_allclose(wk_weight(batch.T, 100.0, axis=0).T, out, atol=1e-12)
    with pytest.raises(ValueError, match="fs"):
        wk_weight(a, 0.0)


def test_weighted_rms_pools_runs():
    _, a = _sine(6.3, 1.0, 100.0, 30.0)
    one = weighted_rms(a[None, :], 0.01)
    two = weighted_rms(np.stack([a, 3 * a]), 0.01)
    assert two == pytest.approx(one * np.sqrt((1 + 9) / 2), rel=1e-12)


def test_vdv_of_a_sine_matches_closed_form():
    # Whole periods, 500 samples per period: Σ sin⁴ = 3N/8 exactly, so VDV = A·(3T/8)^(1/4).
    amplitude, duration = 1.5, 10.0
    _, a = _sine(2.0, amplitude, 1000.0, duration)
    assert vdv(a, 1e-3) == pytest.approx(amplitude * (3 * duration / 8) ** 0.25, rel=1e-12)
    # Per run along the last axis; a constant 2 m/s² for 16 s gives (16·16)^(1/4) = 4.
    np.testing.assert_allclose(vdv(np.stack([np.full(1600, 2.0), np.zeros(1600)]), 0.01),
                               [4.0, 0.0], rtol=1e-12)


@pytest.mark.parametrize("a_w, label", [
    (0.0, "not uncomfortable"),
    (0.3149, "not uncomfortable"),
    (0.315, "a little uncomfortable"),
    (0.55, "a little uncomfortable / fairly uncomfortable"),
    (0.63, "fairly uncomfortable"),
    (0.9, "fairly uncomfortable / uncomfortable"),
    (1.0, "uncomfortable"),
    (1.3, "uncomfortable / very uncomfortable"),
    (1.6, "very uncomfortable"),
    (2.2, "very uncomfortable / extremely uncomfortable"),
    (2.5, "extremely uncomfortable"),
    (10.0, "extremely uncomfortable"),
])
def test_comfort_scale_of_annex_c_with_overlaps(a_w, label):
    assert comfort_category(a_w) == label


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf")])
def test_comfort_scale_rejects_bad_values(bad):
    with pytest.raises(ValueError, match="a_w"):
        comfort_category(bad)
