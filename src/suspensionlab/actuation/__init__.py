"""Actuator models: what the plant gets when a controller commands a setting.

Between the vehicle (which maps actions to commanded settings) and the closed loop
(`rollout.Rollout`, which applies the realised setting); and the sensor models between
the true and the sensed observation (`sensors`). See docs/guide/actuators.md.
"""

from .base import Actuator
from .dynamics import Chain, Delay, Lag, RateLimit, SemiActive
from .model import ActuatorModel, setting_ranges
from .sensors import Sensor, SensorModel

__all__ = ["Actuator", "ActuatorModel", "Chain", "Delay", "Lag", "RateLimit",
           "SemiActive", "Sensor", "SensorModel", "setting_ranges"]
