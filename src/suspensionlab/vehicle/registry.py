"""Which `VehicleModel` a parameter set belongs to: configs name a vehicle by its params.

Adding a vehicle is one entry here (and its module); the envs, the rollout core and
evaluation then take it through `model_for`.
"""

from __future__ import annotations

from .corner_car import FullCar, HalfCar
from .full_car import FullCarParams
from .half_car import HalfCarParams
from .model import QuarterCar, VehicleModel
from .native import VEHICLES  # noqa: F401  (public here too)
from .params import QuarterCarParams

MODELS: dict[type, type] = {QuarterCarParams: QuarterCar, HalfCarParams: HalfCar,
                            FullCarParams: FullCar}
"""Parameter dataclass → model class (constructed with the parameters)."""


def is_vehicle_params(params: object) -> bool:
    """True for an instance of a registered parameter dataclass."""
    return type(params) in MODELS


def model_for(params: object) -> VehicleModel:
    """The vehicle model of a registered parameter set."""
    try:
        return MODELS[type(params)](params)
    except KeyError:
        names = ", ".join(t.__name__ for t in MODELS)
        raise TypeError(f"params of type {type(params).__name__}: must be one of {names}"
                        ) from None




def make_vehicle(name: str) -> VehicleModel:
    """The named vehicle with its default parameters, or the vehicle FMU of a TOML map
    (a name ending in .toml, `fmu_vehicle.FmuVehicle`); InputError for an unknown name."""
    from ..common.validation import InputError

    key = str(name).strip().lower()
    if key.endswith(".toml"):
        from .fmu_vehicle import FmuVehicle

        return FmuVehicle(str(name).strip())
    if key not in VEHICLES:
        raise InputError(f"vehicle = {name!r}: must be one of {', '.join(VEHICLES)} or a "
                         "vehicle FMU's map (.toml)")
    return VEHICLES[key]()


def resolve_vehicle(vehicle: VehicleModel | str | None) -> VehicleModel:
    """A vehicle as the Python API takes it: a `VehicleModel`, one of the CLI's names
    (`VEHICLES`: "quarter", "half", "full", or a vehicle FMU's map ending in .toml), or None
    for the seed's quarter car."""
    if vehicle is None:
        return QuarterCar()
    if isinstance(vehicle, str):
        return make_vehicle(vehicle)
    return vehicle

