"""Seat comfort on any vehicle: We against its closed form, the seat metrics by hand."""

import numpy as np
import pytest

from suspensionlab.controllers import make_controller
from suspensionlab.evaluation.comfort import weighted_acceleration
from suspensionlab.evaluation.metrics import PITCH_FACTOR, ROLL_FACTOR, metrics
from suspensionlab.roads import road_from_spec
from suspensionlab.rollout import simulate
from suspensionlab.rollout.iso2631 import we_response
from suspensionlab.vehicle import QuarterCar
from suspensionlab.vehicle.corner_car import FullCar, HalfCar


def _we_by_hand(f):
    """|We| from ISO 2631-1 Table A.2's factors, written out here: H_h·H_l·H_t."""
    s = 2j * np.pi * f
    w1, w2, w3 = 2 * np.pi * 0.4, 2 * np.pi * 100.0, 2 * np.pi * 1.0
    hh = s**2 / (s**2 + s * w1 * np.sqrt(2) + w1**2)
    hl = w2**2 / (s**2 + s * w2 * np.sqrt(2) + w2**2)
    ht = (1 + s / w3) / (1 + s / (0.63 * w3) + (s / w3) ** 2)
    return np.abs(hh * hl * ht)


def test_we_magnitude_matches_its_definition():
    f = np.array([0.2, 0.5, 1.0, 2.0, 8.0, 31.5])
    np.testing.assert_allclose(np.abs(we_response(f)), _we_by_hand(f), rtol=1e-12)
    assert 0.85 < abs(we_response(1.0)) < 0.9                  # ≈ 0.88 at 1 Hz
    # A rotational sine at 2 Hz is weighted by |We(2)| (after the 0.4 Hz transient).
    fs, t = 200.0, np.arange(0, 40, 1 / 200.0)
    w = weighted_acceleration(np.sin(2 * np.pi * 2.0 * t)[None], 1 / fs, rotational=True)
    rms = np.sqrt(np.mean(w[0, len(t) // 2:] ** 2))
    assert rms == pytest.approx(abs(we_response(2.0)) / np.sqrt(2), rel=1e-3)


def test_quarter_car_seat_is_its_body():
    road = road_from_spec("iso:C", np.random.default_rng(0), length=60.0)
    rec = simulate(QuarterCar(), road, make_controller("skyhook"), steps=200, speed=20.0,
                   substeps=4)
    m = metrics(rec, QuarterCar())
    assert m["wk_rms_a_seat"] == m["wk_rms_a_b"] == m["vibration_total_value"]
    assert m["we_rms_a_pitch"] == 0.0 and m["we_rms_a_roll"] == 0.0


@pytest.mark.parametrize("vehicle", [HalfCar(), FullCar()], ids=["half", "full"])
def test_car_seat_metrics_combine_by_the_standard_factors(vehicle):
    road = road_from_spec("iso2:D", np.random.default_rng(1), length=80.0)
    ctrl = make_controller("passive", vehicle=vehicle)
    rec = simulate(vehicle, road, ctrl, steps=300, speed=20.0, substeps=4)
    m = metrics(rec, vehicle)
    assert m["we_rms_a_pitch"] > 0 and (m["we_rms_a_roll"] > 0) == (vehicle.name == "full")
    expected = np.sqrt(m["wk_rms_a_seat"] ** 2 + (ROLL_FACTOR * m["we_rms_a_roll"]) ** 2
                       + (PITCH_FACTOR * m["we_rms_a_pitch"]) ** 2)
    assert m["vibration_total_value"] == pytest.approx(expected, rel=1e-12)
    assert m["vibration_total_value"] > m["wk_rms_a_seat"]
