"""The cars' sign conventions, pinned physically: ISO 8855 (x forward, y left, z up; pitch
positive nose down, roll positive right side down, i.e. rotations right-handed about y and
x).

A road that rises under the front wheels only lifts the front first: the nose goes up, so
the pitch, its rate and its acceleration are negative. A road that rises under the left
wheels only lifts the left side: the right side is then lower, so roll is positive. Each
check reads the signal the user sees (the state, ``outputs``, the sensors behind the
observations, the seat) and the rows they come from (`car.point_lever`), and the table of
docs/guide/physics.md must name every signal of a car.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from suspensionlab.vehicle import car
from suspensionlab.vehicle.corner_car import FullCar, HalfCar
from suspensionlab.vehicle.full_car import FullCarParams
from suspensionlab.vehicle.half_car import HalfCarParams

DT = 0.01
STEP = 0.02
"""Height of the road step under the raised wheels [m]."""


def _drive(model, raised, steps=8):
    """From rest on a level road, the road under the corners `raised` steps up by STEP:
    (states (steps + 1, S), outputs per step, sensors per step), passive setting."""
    x_r = np.zeros((1, model.n_corners))
    x_r[0, list(raised)] = STEP
    setting = model.actuator(np.zeros((1, model.n_actuators)))
    s = np.zeros((1, model.n_states))
    states, outs, sens = [s[0]], [], []
    for _ in range(steps):
        s = model.step(s, setting, x_r[:, :, None], None, DT)
        states.append(s[0])
        outs.append(model.outputs(s, setting, x_r, None))
        sens.append(model.sensors(s, setting))
    return np.array(states), outs, sens


def test_the_lever_is_iso_8855():
    # A point 1 m ahead dips under positive pitch; a point 1 m to the left rises under
    # positive roll (right side down).
    np.testing.assert_array_equal(car.point_lever(1.0, 0.0), [1.0, -1.0, 0.0])
    np.testing.assert_array_equal(car.point_lever(0.0, 1.0), [1.0, 0.0, 1.0])
    p = FullCarParams(x_seat=0.4, y_seat=0.35)
    g = p.geometry()
    for row, (x, y) in zip(g.T, p.corner_positions, strict=True):
        np.testing.assert_array_equal(row, car.point_lever(x, y))
    assert p.corner_positions[0][0] > 0 and p.corner_positions[0][1] > 0    # fl: ahead, left
    assert p.corner_positions[3][0] < 0 and p.corner_positions[3][1] < 0    # rr: behind, right
    np.testing.assert_array_equal(p.seat_lever, [1.0, -0.4, 0.35])
    np.testing.assert_array_equal(HalfCarParams(x_seat=0.4).seat_lever, [1.0, -0.4])


@pytest.mark.parametrize("model", [HalfCar(), FullCar()], ids=["half", "full"])
def test_a_bump_under_the_front_wheels_pitches_the_nose_up_negative(model):
    front = [i for i, c in enumerate(model.corner_names) if c.startswith("f")]
    states, outs, sens = _drive(model, front)
    D, C = model.geometry.n_dof, model.n_corners
    theta, theta_dot = states[1:, 1], states[1:, D + C + 1]
    assert np.all(theta < 0) and np.all(theta_dot < 0)           # nose up: negative
    assert outs[0]["a_pitch"][0] < 0                              # it starts nose up
    # the front body points rise first, ahead of the rear, in the state and the sensors
    z_corner = states[1:, :D] @ model.geometry.T.T
    assert np.all(z_corner[:, front].min(axis=1) > z_corner[:, len(front):].max(axis=1))
    v_b = np.array([s["v_b"][0] for s in sens])
    assert np.all(v_b[:, front] > 0)
    # heave is the centre of gravity's, up positive; no roll from a symmetric input
    assert np.all(states[1:, 0] > 0)
    if D == 3:
        np.testing.assert_allclose(states[:, 2], 0.0, atol=1e-15)


def test_a_bump_under_the_left_wheels_rolls_the_car_positive():
    model = FullCar(FullCarParams(k_arb_f=8000.0, k_arb_r=4000.0))
    left = [i for i, c in enumerate(model.corner_names) if c.endswith("l")]
    right = [i for i, c in enumerate(model.corner_names) if c.endswith("r")]
    assert [model.params.corner_tracks[i] for i in left] == [0, 0]  # track 0 is the left
    states, outs, sens = _drive(model, left)
    D, C = 3, 4
    phi, phi_dot = states[1:, 2], states[1:, D + C + 2]
    assert np.all(phi > 0) and np.all(phi_dot > 0)               # left up, right down: > 0
    assert outs[0]["a_roll"][0] > 0
    z_corner = states[1:, :D] @ model.geometry.T.T
    assert np.all(z_corner[:, left].min(axis=1) > z_corner[:, right].max(axis=1))
    # the left corners' deflection d = z_c − z_w goes negative (compression) first
    assert np.all(outs[0]["deflection"][0, left] < 0)
    assert np.all(outs[0]["tyre_force"][0, left] > 0)            # compressed tyre pushes up


def test_the_seat_ahead_of_the_centre_of_gravity_feels_the_front():
    """A seat at the front axle moves as the front body point: a_seat = the front corner's
    acceleration (the seat lever and the corner rows are the same function)."""
    p = FullCarParams(x_seat=FullCarParams().a, y_seat=FullCarParams().t_f / 2)
    model = FullCar(p)
    states, outs, _ = _drive(model, [0, 2], steps=3)
    s = states[-1:]
    setting = model.actuator(np.zeros((1, model.n_actuators)))
    corner = model.sensors(s, setting)["a_b"][0, 0]              # the fl body point
    np.testing.assert_allclose(outs[-1]["a_seat"][0], corner, rtol=1e-12)


def _table_names(text: str) -> set[str]:
    """The backticked names in the first column of the signal-convention table."""
    start = text.index("<!-- signal conventions -->")
    names: set[str] = set()
    for line in text[start:].splitlines()[1:]:
        if not line.startswith("|"):
            if names:
                break
            continue
        first = line.split("|")[1]
        names.update(re.findall(r"`([^`]+)`", first))
    return names


def test_the_physics_guide_tabulates_every_car_signal():
    text = (Path(__file__).parents[1] / "docs" / "guide" / "physics.md").read_text("utf-8")
    names = _table_names(text)
    model = FullCar(FullCarParams(nonlinear={"tyre_lift_off": True}))
    wanted = set(model.output_units) | {"u"} | {"z", "theta", "phi", "z_w_<c>"}
    wanted |= {f"{n}_dot" for n in ("z", "theta", "phi", "z_w_<c>")}
    wanted |= set(model.sensors(np.zeros((1, model.n_states)),
                                np.zeros((1, model.n_actuators))))   # the observations' own
    missing = wanted - names
    assert not missing, f"docs/guide/physics.md's convention table misses {sorted(missing)}"
