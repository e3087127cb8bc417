"""Vehicle physics (numpy): parameters, the batched step, the linear model."""

from . import car
from .linear import (
    LinearPlant,
    frequency_response,
    linear_plant,
    natural_frequencies,
    read_linear,
    state_space,
)
from .model import QuarterCar, VehicleModel
from .params import PAPER, QuarterCarParams, action_to_actuator, actuator_to_action
from .quarter_car import actuator_force, derivatives, step, suspension_force, tyre_force

__all__ = [
    "car",
    "LinearPlant",
    "PAPER",
    "QuarterCar",
    "QuarterCarParams",
    "VehicleModel",
    "action_to_actuator",
    "actuator_force",
    "actuator_to_action",
    "derivatives",
    "frequency_response",
    "linear_plant",
    "natural_frequencies",
    "read_linear",
    "state_space",
    "step",
    "suspension_force",
    "tyre_force",
]
