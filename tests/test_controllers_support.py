"""The registry's table of what each law drives: every (law, vehicle, actuator) pair it
declares is built and acts on that vehicle's observation with the right action width, and
every pair it does not declare is refused in one line before anything is built."""

from __future__ import annotations

import numpy as np
import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.controllers import registry
from suspensionlab.controllers.names import CAR_NAMES, CLASSIC_NAMES, PREVIEW_NAMES
from suspensionlab.rollout import observations
from suspensionlab.vehicle.corner_car import FullCar, HalfCar
from suspensionlab.vehicle.model import QuarterCar

FORCE = 4000.0


def vehicle(kind: str, actuator: str):
    f = None if actuator == registry.SEED else FORCE
    return {"quarter": QuarterCar, "half": HalfCar, "full": FullCar}[kind](force_max=f)


PAIRS = [(name, kind, act) for name in registry.LAWS for kind in registry.EVERY_VEHICLE
         for act in registry.BOTH]


def test_the_table_lists_every_named_law_in_the_names_order():
    assert tuple(registry.LAWS) == (*CLASSIC_NAMES, *PREVIEW_NAMES, *CAR_NAMES)


@pytest.mark.parametrize(("name", "kind", "act"), PAIRS)
def test_each_pair_is_built_where_declared_and_refused_elsewhere(name, kind, act):
    car = vehicle(kind, act)
    law = registry.LAWS[name]
    declared = kind in law.vehicles and act in law.actuators
    assert (registry.supports(name, car) is None) == declared
    if not declared:
        with pytest.raises(InputError, match=rf"^controller = '{name}': ") as err:
            registry.make_controller(name, vehicle=car)
        assert "\n" not in str(err.value)
        return
    ctrl = registry.make_controller(name, vehicle=car)
    obs_set = getattr(ctrl, "observation", "paper")
    d = observations.dimension(obs_set, car.n_states, car.n_corners)
    ctrl.reset(3)
    a = np.asarray(ctrl.act(np.random.default_rng(0).normal(0.0, 0.01, (3, d))))
    assert a.shape == (3, car.n_actuators)
    assert np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1.0)


def test_modal_skyhook_on_the_force_actuator_commands_its_modal_forces_clipped():
    car = vehicle("full", registry.FORCE)
    ctrl = registry.make_controller("modal-skyhook", vehicle=car)
    d = observations.dimension("state", car.n_states, car.n_corners)
    obs = np.random.default_rng(1).normal(0.0, 0.05, (4, d))
    np.testing.assert_allclose(ctrl.act(obs), np.clip(ctrl.forces(obs) / FORCE, -1, 1),
                               rtol=0, atol=0)


def test_kinds_read_off_the_vehicle():
    assert registry.vehicle_kind(None) == "quarter"
    assert registry.actuator_kind(None) == "seed"
    assert registry.vehicle_kind(vehicle("full", "seed")) == "full"
    assert registry.actuator_kind(vehicle("half", "force")) == "force"
