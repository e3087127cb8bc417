import math

import numpy as np
import pytest

from suspensionlab.vehicle import PAPER, QuarterCarParams, action_to_actuator, actuator_to_action


def test_defaults_are_table_one():
    p = QuarterCarParams()
    assert (p.m_b, p.m_w, p.k_b, p.c_b, p.k_w, p.c_w) == (450, 45, 15000, 1500, 150000, 0)
    assert (p.k_a_min, p.k_a_max, p.c_a_min, p.c_a_max) == (-2500, 5000, -600, 600)


@pytest.mark.parametrize("field,value,allowed", [
    ("m_b", 0.0, "> 0"), ("m_w", -1.0, "> 0"), ("k_b", -5.0, "> 0"), ("k_w", 0.0, "> 0"),
    ("c_b", -1.0, ">= 0"), ("c_w", -0.1, ">= 0"), ("m_b", math.nan, "finite"),
    ("k_a_min", 6000.0, "<= k_a_max"), ("c_a_min", 700.0, "<= c_a_max"),
    ("k_a_min", -20000.0, "k_b + k_a"), ("c_a_min", -2000.0, "c_b + c_a"),
])
def test_invalid_values_name_field_value_and_rule(field, value, allowed):
    with pytest.raises(ValueError) as err:
        QuarterCarParams(**{field: value})
    msg = str(err.value)
    assert msg.startswith(f"{field} = ") and allowed in msg and "\n" not in msg


def test_action_map_authors_order_and_asymmetry():
    a = np.array([[1.0, 1.0], [-1.0, -1.0], [0.5, 0.2], [-0.25, -0.4], [0.0, 0.0]])
    k_a, c_a = action_to_actuator(a)
    np.testing.assert_allclose(c_a, [600, -600, 300, -150, 0])
    np.testing.assert_allclose(k_a, [5000, -2500, 1000, -1000, 0])


def test_action_map_clips_and_rejects_nonfinite():
    k_a, c_a = action_to_actuator(np.array([[3.0, -7.0]]))
    assert (k_a[0], c_a[0]) == (-2500, 600)
    with pytest.raises(ValueError, match="non-finite"):
        action_to_actuator(np.array([[np.nan, 0.0]]))


def test_actuator_to_action_inverts_the_map():
    rng = np.random.default_rng(0)
    a = rng.uniform(-1, 1, (100, 2))
    k_a, c_a = action_to_actuator(a, PAPER)
    np.testing.assert_allclose(actuator_to_action(k_a, c_a, PAPER), a, atol=1e-15)
