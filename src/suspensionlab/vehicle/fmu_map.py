"""The TOML map of a vehicle FMU: which FMU it is, the layout it presents, and which of its
variables is each of the project's signals (`fmu_vehicle` steps it; the format is in
docs/guide/cosimulation.md).

`load_map` reads and checks the file itself, `design_model` builds the native model of its
layout (the model controllers are designed on) and `signal_names` lists what a layout needs;
every problem is one `InputError` line naming the map and the key.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from ..common.validation import InputError
from .native import VEHICLES

_KEYS = ("fmu", "vehicle", "force_max", "design", "parameters", "variables")
"""The keys of a map."""


def require_fmpy():
    """The fmpy module, or `InputError` naming the extra that installs it."""
    try:
        import fmpy
    except ImportError as exc:
        raise InputError("a vehicle FMU needs FMPy: pip install 'suspensionlab[fmi]'") from exc
    return fmpy


@dataclass(frozen=True)
class FmuMap:
    """A vehicle FMU and how its variables map onto the project's signals."""

    path: Path
    """The TOML map."""
    fmu: Path
    """The .fmu file."""
    vehicle: str
    """The layout: quarter, half or full."""
    force_max: float | None = None
    """The force actuator's bound F_max [N]; None: the seed's (c_a, k_a) actuator."""
    design: dict = field(default_factory=dict)
    """Fields of the design model's parameters."""
    parameters: dict = field(default_factory=dict)
    """FMU parameter name → value, set at initialization."""
    variables: dict = field(default_factory=dict)
    """Project name → FMU variable name (the others: the same name)."""


def _toml():
    """The TOML reader: the standard library's (Python >= 3.11) or tomli (the ``fmi``
    extra installs it on 3.10)."""
    try:
        import tomllib
    except ModuleNotFoundError:                      # Python 3.10
        try:
            import tomli as tomllib
        except ModuleNotFoundError:
            raise InputError("reading a vehicle FMU map on Python 3.10 needs tomli: pip "
                             "install 'suspensionlab[fmi]'") from None
    return tomllib


def load_map(path: str | Path) -> FmuMap:
    """Read and check a TOML map (not yet against the FMU); `InputError` in one line."""
    path = Path(path)
    tomllib = _toml()
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"--vehicle = {str(path)!r}: cannot read the FMU map "
                         f"({exc.strerror or exc})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a TOML file ({exc})") from None
    for key in data:
        if key not in _KEYS:
            raise InputError(f"{path}: key {key!r}: must be one of {', '.join(_KEYS)}")
    for key in ("fmu", "vehicle"):
        if not isinstance(data.get(key), str):
            raise InputError(f"{path}: {key} = {data.get(key)!r}: must be a string (the "
                             + ("FMU file, relative to the map)" if key == "fmu" else
                                "layout: quarter, half or full)"))
    for key in ("design", "parameters", "variables"):
        if not isinstance(data.get(key, {}), dict):
            raise InputError(f"{path}: {key} = {data[key]!r}: must be a table [{key}]")
    for name, value in data.get("parameters", {}).items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{path}: [parameters] {name} = {value!r}: must be a number")
    for name, value in data.get("variables", {}).items():
        if not isinstance(value, str):
            raise InputError(f"{path}: [variables] {name} = {value!r}: must be the FMU "
                             "variable's name (a string)")
    force_max = data.get("force_max")
    if force_max is not None and (isinstance(force_max, bool)
                                  or not isinstance(force_max, (int, float))):
        raise InputError(f"{path}: force_max = {force_max!r}: must be a force bound [N]")
    fmu = Path(data["fmu"])
    return FmuMap(path, fmu if fmu.is_absolute() else path.parent / fmu, data["vehicle"],
                  None if force_max is None else float(force_max),
                  dict(data.get("design", {})), {k: float(v) for k, v in
                                                 data.get("parameters", {}).items()},
                  dict(data.get("variables", {})))


def fmu_fields(vehicle) -> dict:
    """{"vehicle_fmu": {"fmu": path, "map": path}} for a vehicle FMU (what a result file
    records beside the design model's "params"), {} for a native model."""
    m = getattr(vehicle, "fmu_map", None)
    return {} if m is None else {"vehicle_fmu": {"fmu": str(m.fmu), "map": str(m.path)}}


def design_model(fmap: FmuMap):
    """The native model of the map's layout, with its [design] parameters and actuator."""
    key = fmap.vehicle.strip().lower()
    if key not in VEHICLES:
        raise InputError(f"{fmap.path}: vehicle = {fmap.vehicle!r}: must be one of "
                         f"{', '.join(VEHICLES)}")
    cls = VEHICLES[key]
    params = cls().params
    names = {f.name for f in dataclasses.fields(params)} - {"nonlinear"}
    for name in fmap.design:
        if name not in names:
            raise InputError(f"{fmap.path}: [design] {name!r}: not a field of "
                             f"{type(params).__name__} ({', '.join(sorted(names))})")
    return cls(dataclasses.replace(params, **fmap.design), force_max=fmap.force_max)


def signal_names(model) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...],
                                  tuple[str, ...]]:
    """(required inputs, optional inputs, required outputs, optional outputs) of a layout."""
    corners = tuple(getattr(model, "corner_names", ()))
    each = (lambda s: tuple(f"{s}_{c}" for c in corners)) if corners else (lambda s: (s,))
    inputs = (*each("x_r"), *model.actuator_names)
    per = ("deflection", "suspension_force", "actuator_force", "actuator_power", "tyre_force")
    body = ("a_b",) if not corners else (
        "a_b", "a_pitch", *(("a_roll",) if len(model.body_names) == 3 else ()), "a_seat")
    outputs = (*model.state_names, *body, *(n for p in per for n in each(p)))
    return inputs, each("v_r"), outputs, tuple(f"{b}_mid" for b in body)
