"""Controllers by name: `make_controller("skyhook")`, `make_controller("pretrained")`, a path.

==================  =================================================  ===========
name                controller                                         observation
==================  =================================================  ===========
passive             k_a = c_a = 0                                      paper
skyhook-onoff       `SkyhookOnOff`                                     paper
skyhook             `Skyhook` (continuous, clipped)                    paper
skyhook-stiffness   `SkyhookStiffness` (with stiffness switching)      extended
groundhook          `Groundhook` (continuous, clipped)                 paper
hybrid              `Hybrid` skyhook–groundhook                        paper
add                 `ADD`                                              extended
add-stiffness       `ADD` switching k_a too                            extended
sh-add              `SkyhookADD` (mixed SH–ADD)                        extended
lqr                 `ClippedLQR`                                       state
preview-lqr         `PreviewLQR`, 50 samples ahead (0.5 s at dt 0.01)  state-preview:50
                    (`CarPreviewLQR` on a car, 50 ahead of each wheel)
mpc                 `MPC`, OSQP, H = 50 steps, 50 samples ahead        state-preview:50
                    (`CarMPC` on a car, 50 ahead of each wheel)
modal-skyhook       `ModalSkyhook`: heave/pitch/roll sky-hook (cars)   state
pretrained          the shipped policy (`policy.load_policy`)          its own
pretrained-preview  the shipped road-preview policy (1 s ahead)        its own
PATH                a .safetensors policy file or the authors' .pt     its own
per-corner:P        quarter-car policy P on each corner of a car       P's
==================  =================================================  ===========

Classic laws take their tuned gains (`controllers.tuned`); the preview laws take the
LQR's. The preview laws (`PREVIEW_NAMES`) are designed at the paper's control step
dt = 0.01 s (50 samples = 0.5 s, 0.5 m at 1 m/s); they are not classic laws (no per-corner
form, not among compare's default starts). On a half or full car (``vehicle``) the classic
laws run per corner (`per_corner`), ``lqr`` is `car_lqr.CarLQR`, ``preview-lqr``
`car_preview_lqr.CarPreviewLQR` and ``mpc`` `mpc.CarMPC` on the car's linear model, and
``modal-skyhook`` is for cars only. A quarter-car policy runs on a car only when asked:
``per-corner:pretrained`` drives each corner with it, on that corner's readings.

Each named law is registered (`LAWS`) with the vehicles (quarter, half, full) and actuators
(the seed's (c_a, k_a), the force actuator) it drives; `supports` says why a pair is refused
and `make_controller` refuses it before building anything:

==================  ===================  ============
law                 vehicles             actuators
==================  ===================  ============
passive, lqr        quarter, half, full  seed, force
preview-lqr, mpc    quarter, half, full  seed, force
skyhook … sh-add    quarter, half, full  seed
modal-skyhook       half, full           seed, force
==================  ===================  ============
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..common.validation import InputError, require
from ..vehicle.params import PAPER, QuarterCarParams
from ..vehicle.registry import resolve_vehicle
from .add import ADD, SkyhookADD
from .base import Controller, Passive
from .car_lqr import CarLQR
from .car_preview_lqr import CarPreviewLQR
from .groundhook import Groundhook, Hybrid
from .lqr import ClippedLQR
from .modal_skyhook import ModalSkyhook
from .mpc import MPC, CarMPC
from .names import (  # noqa: F401  (public here too)
    CAR_NAMES,
    CLASSIC_NAMES,
    CONTROLLER_NAMES,
    PER_CORNER_PREFIX,
    POLICY_SUFFIXES,
    PREVIEW_NAMES,
    SHIPPED_NAMES,
)
from .per_corner import PerCorner
from .policy import load_policy
from .preview_lqr import PreviewLQR
from .skyhook import Skyhook, SkyhookOnOff, SkyhookStiffness

QUARTER, HALF, FULL = "quarter", "half", "full"
SEED, FORCE = "seed", "force"
"""Actuator kinds: the seed's (c_a, k_a) per corner, or the fully active force u = F_max·a."""
EVERY_VEHICLE = (QUARTER, HALF, FULL)
CARS = (HALF, FULL)
BOTH = (SEED, FORCE)


@dataclass(frozen=True)
class Law:
    """A named controller: what it drives and how it is built.

    `make_controller` refuses a vehicle or actuator outside `vehicles` × `actuators` in one
    line before building anything, and the command line reads the same table (`supports`).
    """

    name: str
    vehicles: tuple[str, ...]
    """Vehicle kinds it drives (`vehicle_kind`)."""
    actuators: tuple[str, ...]
    """Actuator kinds it commands (`actuator_kind`)."""
    build: Callable[[QuarterCarParams, object], Controller]
    """(the quarter car's params, the vehicle or None) → the controller."""


def vehicle_kind(vehicle) -> str:
    """"quarter", "half" or "full": a vehicle by its corners (None: the seed's quarter car)."""
    n = 1 if vehicle is None else vehicle.n_corners
    return {1: QUARTER, 2: HALF, 4: FULL}.get(n, f"{n}-corner")


def actuator_kind(vehicle) -> str:
    """"seed" ((c_a, k_a) per corner) or "force" (`force_max` set)."""
    return SEED if getattr(vehicle, "force_max", None) is None else FORCE


def _passive(p, vehicle):
    if vehicle is None:
        return Passive()
    return Passive(vehicle.n_actuators)


def _classic(law: Callable[[QuarterCarParams], Controller]):
    """A quarter-car law: on its quarter car, or on each corner of a car (`PerCorner`)."""
    def build(p, vehicle):
        if vehicle is not None and vehicle.n_corners > 1:
            return PerCorner(law, vehicle)
        return law(p)
    return build


def _lqr(p, vehicle):
    if vehicle is not None and vehicle.n_corners > 1:
        return CarLQR(vehicle)                        # on the car's own linear model
    return ClippedLQR(p, force_max=getattr(vehicle, "force_max", None))


def _previewed(cls, car_cls=None):
    def build(p, vehicle):
        if vehicle is not None and vehicle.n_corners > 1:
            return car_cls(vehicle)                   # on the car's own linear model
        return cls(p, force_max=getattr(vehicle, "force_max", None))
    return build


def _law(name, vehicles, actuators, build) -> tuple[str, Law]:
    return name, Law(name, vehicles, actuators, build)


# Keyed by `names.CLASSIC_NAMES`, `PREVIEW_NAMES` and `CAR_NAMES`, in their order (a test
# pins it).
LAWS: dict[str, Law] = dict([
    _law("passive", EVERY_VEHICLE, BOTH, _passive),
    _law("skyhook-onoff", EVERY_VEHICLE, (SEED,), _classic(SkyhookOnOff)),
    _law("skyhook", EVERY_VEHICLE, (SEED,), _classic(Skyhook)),
    _law("skyhook-stiffness", EVERY_VEHICLE, (SEED,), _classic(SkyhookStiffness)),
    _law("groundhook", EVERY_VEHICLE, (SEED,), _classic(Groundhook)),
    _law("hybrid", EVERY_VEHICLE, (SEED,), _classic(Hybrid)),
    _law("add", EVERY_VEHICLE, (SEED,), _classic(ADD)),
    _law("add-stiffness", EVERY_VEHICLE, (SEED,),
         _classic(lambda p: ADD(p, stiffness=True, name="add-stiffness"))),
    _law("sh-add", EVERY_VEHICLE, (SEED,), _classic(SkyhookADD)),
    _law("lqr", EVERY_VEHICLE, BOTH, _lqr),
    _law("preview-lqr", EVERY_VEHICLE, BOTH, _previewed(PreviewLQR, CarPreviewLQR)),
    _law("mpc", EVERY_VEHICLE, BOTH, _previewed(MPC, CarMPC)),
    _law("modal-skyhook", CARS, BOTH, lambda p, vehicle: ModalSkyhook(vehicle)),
])
"""Every named law with the vehicles and actuators it supports."""


def supports(name: str, vehicle=None) -> str | None:
    """None if the law `name` drives `vehicle` (None: the seed's quarter car), else why not
    (one line: what it drives). Policies and shipped names are checked when loaded."""
    law = LAWS[name]
    kind, act = vehicle_kind(vehicle), actuator_kind(vehicle)
    if kind not in law.vehicles:
        if law.vehicles == CARS:
            return "used on a half or full car (--vehicle half|full)"
        if law.vehicles == (QUARTER,):
            what = "the preview laws act" if name in PREVIEW_NAMES else "it acts"
            return f"{what} on the quarter car only, not on the {kind} car"
        return f"used on a {' or '.join(law.vehicles)} car"
    if act not in law.actuators:
        corner = " per corner" if kind != QUARTER else ""
        return (f"lqr, passive or a policy with one action{corner} on the force actuator "
                "(the other classic laws command (k_a, c_a))")
    return None


def make_controller(name_or_path: str | Path, params: QuarterCarParams = PAPER,
                    vehicle=None) -> Controller:
    """The controller a name (see the module docstring) or a policy file path names.

    Parameters
    ----------
    name_or_path : str or Path
        One of `CONTROLLER_NAMES`, or a path to a policy file (.safetensors, or
        the authors' PyTorch state_dict .pt/.pth).
    params : QuarterCarParams
        The quarter car the classic laws act on (bounds, c_b, the linear model for LQR).
        Learned policies carry their own action map and ignore it.
    vehicle : VehicleModel or str, optional
        The vehicle the law drives, or its name ("quarter", "half", "full"). A quarter
        car supplies `params`; on a car with corners (half, full) the classic laws run per
        corner (`per_corner.PerCorner`), each on its corner's quarter car, ``lqr`` is
        `car_lqr.CarLQR` and passive acts on every actuator.

    Raises
    ------
    InputError
        For an unknown name.
    FileNotFoundError
        For a missing policy file (or a shipped name when none is shipped).
    """
    spec = str(name_or_path).strip()
    key = spec.lower()
    if vehicle is not None:
        vehicle = resolve_vehicle(vehicle)
    car = vehicle is not None and vehicle.n_corners > 1
    if vehicle is not None and not car:
        params = vehicle.params                 # a quarter car: its own parameters
    if key.startswith(PER_CORNER_PREFIX):
        inner = spec[len(PER_CORNER_PREFIX):].strip()
        require(car, "controller", spec, "used on a half or full car (--vehicle half|full)")
        policy = make_controller(inner)
        require(getattr(policy, "vehicle", None) == "quarter", "controller", spec,
                f"a quarter-car policy after {PER_CORNER_PREFIX!r} (the classic laws run "
                "per corner on a car by their own name)")
        return PerCorner(lambda corner: policy, vehicle)     # stateless: one for every corner
    if key in LAWS:
        why = supports(key, vehicle)
        if why is not None:
            raise InputError(f"controller = {spec!r}: {why}")
        return LAWS[key].build(params, vehicle)
    if key in SHIPPED_NAMES or Path(spec).suffix.lower() in POLICY_SUFFIXES:
        return load_policy(key if key in SHIPPED_NAMES else spec)
    if Path(spec).is_file():
        return load_policy(spec)
    raise InputError(f"controller = {spec!r}: must be one of {', '.join(CONTROLLER_NAMES)} "
                     f"or a policy file path ({', '.join(POLICY_SUFFIXES)})")
