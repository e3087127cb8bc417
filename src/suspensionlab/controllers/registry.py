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
mpc                 `MPC`, OSQP, H = 50 steps, 50 samples ahead        state-preview:50
modal-skyhook       `ModalSkyhook`: heave/pitch/roll sky-hook (cars)   state
pretrained          the shipped policy (`policy.load_policy`)          its own
pretrained-preview  the shipped road-preview policy (1 s ahead)        its own
PATH                a .safetensors policy file or the authors' .pt     its own
per-corner:P        quarter-car policy P on each corner of a car       P's
==================  =================================================  ===========

Classic laws take their tuned gains (`controllers.tuned`); the preview laws take the
LQR's. The preview laws (`PREVIEW_NAMES`) are designed for the quarter car at the
paper's control step dt = 0.01 s (50 samples = 0.5 s, 0.5 m at 1 m/s); they are not
classic laws (no per-corner form, not among compare's default starts). On a half or
full car (``vehicle``) the classic laws run per corner (`per_corner`), ``lqr`` is
`car_lqr.CarLQR` on the car's linear model, and ``modal-skyhook`` is for cars only. A
quarter-car policy runs on a car only when asked: ``per-corner:pretrained`` drives each
corner with it, on that corner's readings.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..common.validation import InputError, require
from ..vehicle.params import PAPER, QuarterCarParams
from ..vehicle.registry import resolve_vehicle
from .add import ADD, SkyhookADD
from .base import Controller, Passive
from .car_lqr import CarLQR
from .groundhook import Groundhook, Hybrid
from .lqr import ClippedLQR
from .modal_skyhook import ModalSkyhook
from .mpc import MPC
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

# Keyed by `names.CLASSIC_NAMES` and `names.PREVIEW_NAMES`, in their order (a test pins it).
_CLASSIC: dict[str, Callable[[QuarterCarParams], Controller]] = {
    "passive": lambda p: Passive(),
    "skyhook-onoff": lambda p: SkyhookOnOff(p),
    "skyhook": lambda p: Skyhook(p),
    "skyhook-stiffness": lambda p: SkyhookStiffness(p),
    "groundhook": lambda p: Groundhook(p),
    "hybrid": lambda p: Hybrid(p),
    "add": lambda p: ADD(p),
    "add-stiffness": lambda p: ADD(p, stiffness=True, name="add-stiffness"),
    "sh-add": lambda p: SkyhookADD(p),
    "lqr": lambda p: ClippedLQR(p),
}

_PREVIEW: dict[str, Callable[..., Controller]] = {
    "preview-lqr": lambda p, force_max=None: PreviewLQR(p, force_max=force_max),
    "mpc": lambda p, force_max=None: MPC(p, force_max=force_max),
}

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
    if key in CAR_NAMES:
        require(car, "controller", spec, "used on a half or full car (--vehicle half|full)")
        return ModalSkyhook(vehicle)
    if key in _CLASSIC and car:
        if getattr(vehicle, "force_max", None) is not None:
            require(key in ("lqr", "passive"), "controller", spec,
                    "lqr, passive or a policy with one action per corner on the force "
                    "actuator (the other classic laws command (k_a, c_a))")
        if key == "passive":
            return Passive(vehicle.n_actuators)
        if key == "lqr":
            return CarLQR(vehicle)          # on the car's own linear model
        return PerCorner(_CLASSIC[key], vehicle)
    force_max = getattr(vehicle, "force_max", None)
    if force_max is not None and key in _CLASSIC:
        # The force actuator: LQR's force is realisable as it is (clipped); passive is 0.
        require(key in ("lqr", "passive"), "controller", spec,
                "lqr, passive or a policy with one action on the force actuator "
                "(the other classic laws command (k_a, c_a))")
        return Passive(1) if key == "passive" else ClippedLQR(params, force_max=force_max)
    if key in _CLASSIC:
        return _CLASSIC[key](params)
    if key in _PREVIEW:
        if vehicle is not None and vehicle.n_corners > 1:
            raise InputError(f"controller = {spec!r}: the preview laws act on the quarter car "
                             f"only, not on {getattr(vehicle, 'name', 'this vehicle')!r}")
        return _PREVIEW[key](params, force_max=force_max)
    if key in SHIPPED_NAMES or Path(spec).suffix.lower() in POLICY_SUFFIXES:
        return load_policy(key if key in SHIPPED_NAMES else spec)
    if Path(spec).is_file():
        return load_policy(spec)
    raise InputError(f"controller = {spec!r}: must be one of {', '.join(CONTROLLER_NAMES)} "
                     f"or a policy file path ({', '.join(POLICY_SUFFIXES)})")
