"""simulate(): record alignment and the road velocity felt through tyre damping."""

import numpy as np
import pytest

from suspensionlab.controllers import Passive
from suspensionlab.envs import SuspensionEnv
from suspensionlab.roads import RoadProfile
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle import QuarterCar, QuarterCarParams

SLOPE = 0.02
"""Road gradient of the ramp [-]."""


def _ramp(length: float = 200.0) -> RoadProfile:
    x = np.linspace(0.0, length, 2001)
    return RoadProfile(x, SLOPE * x, name="ramp")


def test_tyre_damping_feels_the_road_velocity_on_a_ramp():
    """On a constant ramp the car climbs with the road. The road is held over each sub-step
    of h = dt/4, so at a sub-step's start the wheel sits v_r·h/2 below the road sample
    (the hold's half-sample lag). If the road velocity were not felt through c_w, c_w·ẋ_w
    would act as a drag and the wheel would lag by a further c_w·v_r/k_w (4e-4 m here)."""
    params = QuarterCarParams(c_w=300.0)
    speed = 10.0
    rec = simulate(QuarterCar(params), _ramp(), Passive(), steps=800, speed=speed, substeps=4)
    v_r = SLOPE * speed
    lag = params.c_w * v_r / params.k_w
    assert lag == pytest.approx(4e-4)
    tyre_deflection = rec.x_r[0, -100:] - rec.x_w[0, -100:]
    hold_lag = v_r * (0.01 / 4) / 2
    np.testing.assert_allclose(tyre_deflection, hold_lag, atol=0.01 * lag)
    np.testing.assert_allclose(rec.v_b[0, -100:], v_r, rtol=1e-3)     # the body climbs at v_r


def test_env_and_simulate_agree_with_tyre_damping():
    params = QuarterCarParams(c_w=300.0)
    road = _ramp()
    rec = simulate(QuarterCar(params), road, Passive(), steps=50, speed=10.0, substeps=4)
    env = SuspensionEnv("iso", params=params, speed=10.0, substeps=4, max_steps=50)
    env.reset(seed=0, options={"road": road, "speed": 10.0})
    for k in range(50):
        _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
        assert info["tyre_force"] == pytest.approx(rec.tyre_force[0, k], abs=1e-9)
        assert info["a_b"] == pytest.approx(rec.a_b[0, k], abs=1e-12)
