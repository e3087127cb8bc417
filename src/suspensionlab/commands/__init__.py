"""The command layer: one module per CLI command, each exposing
``COMMANDS = {name: (help, add_arguments, run)}``.

Modules import nothing heavy (torch, matplotlib, numba) at module level, so
that ``suspensionlab --help`` stays fast; `cli.py` lists them.
"""


_TRUE, _FALSE = ("true", "yes", "on"), ("false", "no", "off")


def literal(text: str):
    """A ``--set`` VALUE: a Python literal (``256``, ``1e-3``, ``[32, 32]``, ``None``), else
    a float (``nan``, ``inf``), else the text; ``true``/``false`` (any case) are booleans."""
    import ast

    text = text.strip()
    try:
        value = ast.literal_eval(text)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        try:
            value = float(text)             # nan, inf, 1_0.5e3 ...
        except ValueError:
            value = text
    if isinstance(value, str) and value.lower() in _TRUE + _FALSE:
        value = value.lower() in _TRUE
    return value


PLANT_FIELDS = ("a field of the vehicle's parameters (quarter: m_b, k_w, ...; half, full: "
                "m_s, a, ...), nonlinear.<field> or force_max")
"""What ``simulate --set`` accepts."""


def add_plant_argument(p) -> None:
    """The ``--set FIELD=VALUE`` option of the vehicle plant (repeatable)."""
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="vehicle plant: a parameter (--set m_b=500), a nonlinearity "
                        "(--set nonlinear.tyre_lift_off=true --set nonlinear.bump_stop_gap="
                        "0.08) or the force actuator (--set force_max=2000 [N]); repeatable")


def plant_from_args(vehicle, items: list[str]):
    """`vehicle` with the ``--set`` items applied; `InputError` naming a bad one."""
    import dataclasses

    from ..common.validation import InputError, require
    from ..vehicle.nonlinear import Nonlinearities
    from ..vehicle.registry import VEHICLES

    if not items:
        return vehicle
    require(type(vehicle) in VEHICLES.values(), "--set", items[0],
            f"used only with --vehicle {'|'.join(VEHICLES)} (a vehicle FMU's map sets its "
            "own)")
    names = {f.name for f in dataclasses.fields(vehicle.params)} - {"nonlinear"}
    nl_names = {f.name for f in dataclasses.fields(Nonlinearities)}
    top, nl, force_max = {}, {}, vehicle.force_max
    for item in items:
        key, sep, text = str(item).partition("=")
        key = key.strip()
        sub = key.removeprefix("nonlinear.")
        ok = bool(sep) and (key in names or key == "force_max"
                            or (key.startswith("nonlinear.") and sub in nl_names))
        require(ok, "--set", item, f"FIELD=VALUE with FIELD {PLANT_FIELDS}")
        value = literal(text)
        if key == "force_max":
            force_max = value
        elif key.startswith("nonlinear."):
            nl[sub] = value
        else:
            top[key] = value
    p = vehicle.params
    try:
        nonlinear = dataclasses.replace(p.nonlinear, **nl) if nl else p.nonlinear
        return type(vehicle)(dataclasses.replace(p, **top, nonlinear=nonlinear),
                             force_max=force_max)
    except InputError as exc:
        raise InputError(f"--set {exc}") from None


def add_vehicle_argument(p, extra: str = "") -> None:
    """The ``--vehicle quarter|half|full|MAP.toml`` option of the commands that simulate
    (`options.add_vehicle`, the shared vocabulary)."""
    from .options import add_vehicle

    add_vehicle(p, extra=extra)


def add_preview_arguments(p) -> None:
    """The preview sensor options (`actuation.preview`) of the commands that simulate: they
    apply to every controller whose observation has a preview (preview-lqr, mpc, preview
    policies); the metrics use the true road."""
    g = p.add_argument_group("preview sensor (controllers with a preview observation)")
    g.add_argument("--preview-basis", default="time", choices=("time", "distance"),
                   help="samples at fixed times (j·spacing s) or distances (j·spacing m) "
                        "ahead (default time)")
    g.add_argument("--preview-spacing", type=float, default=None,
                   help="sample spacing [s or m] (default: one control step; required for "
                        "distance)")
    g.add_argument("--preview-noise", type=float, default=0.0,
                   help="Gaussian error per sample and step, standard deviation [m] (default 0)")
    g.add_argument("--preview-bias", type=float, default=0.0,
                   help="constant error of every sample [m] (default 0)")
    g.add_argument("--preview-range", type=float, default=None,
                   help="farthest distance the sensor sees [m] (default unlimited)")
    g.add_argument("--preview-beyond", default="zero", choices=("zero", "hold"),
                   help="a sample beyond the range reads 0 or holds the farthest seen "
                        "(default zero)")
    g.add_argument("--preview-seed", type=int, default=0,
                   help="seed of the preview noise (default 0)")


def preview_from_args(args):
    """The `PreviewModel` of the ``--preview-*`` options; None for the error-free default."""
    from ..actuation.preview import PreviewModel, validate

    validate(args.preview_basis, args.preview_spacing, args.preview_noise, args.preview_bias,
             args.preview_range, args.preview_beyond, args.preview_seed, prefix="--preview-")
    spec = PreviewModel(args.preview_basis, args.preview_spacing, args.preview_noise,
                        args.preview_bias, args.preview_range, args.preview_beyond,
                        args.preview_seed)
    return None if spec.ideal else spec
