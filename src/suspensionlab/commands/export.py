"""`suspensionlab export`: a learned policy as ONNX or dependency-free C, with a manifest, or a
controller or a vehicle plant as an FMI 2.0 Co-Simulation FMU.

onnx is imported only when the ONNX format is asked for (the ``export`` extra); FMPy, which
checks an FMU, only for --format fmu and only if installed (the ``fmi`` extra).
"""

from __future__ import annotations

import argparse
import shlex
import sys

from . import add_plant_argument, plant_from_args
from .options import add_controller, add_out, add_vehicle, print_written


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_controller(p, "pretrained | PATH (.safetensors policy file or the authors' actor "
                      ".pt); --format fmu also takes pretrained-preview and the closed-form "
                      "laws (passive, skyhook, groundhook, add, ...) (default pretrained)",
                   default=None, deprecated=("--policy",))
    add_vehicle(p, "--format fmu only: write this vehicle as a plant FMU instead of a "
                   "controller: quarter, half or full (its RK4 step, road heights in, the "
                   "record's outputs out); --set changes its parameters or gives it the force "
                   "actuator (--set force_max=2000)", default=None)
    add_plant_argument(p)
    p.add_argument("--format", required=True, choices=("onnx", "c", "fmu"),
                   help="onnx: NAME.onnx (dynamic batch) + NAME_b1.onnx (batch 1), opset 17; "
                        "c: NAME.h + NAME.c, C99, float64 and float32 functions; "
                        "fmu: an FMI 2.0 Co-Simulation FMU (binary for this platform and "
                        "sources), modelIdentifier NAME")
    add_out(p, "output folder (created if missing); for --format fmu the .fmu file",
            required=True)
    p.add_argument("--name", default=None,
                   help="file stem and C symbol prefix (default policy; plant with "
                        "--vehicle)")
    p.add_argument("--normalise", action=argparse.BooleanOptionalAction, default=True,
                   help="fold the observation normalisation (obs·obs_scale) in, so the input "
                        "is in SI units (default on)")
    p.add_argument("--actuator-map", action=argparse.BooleanOptionalAction, default=False,
                   help="fold the action-to-actuator map in: outputs c_a [N·s/m], k_a [N/m] "
                        "instead of actions in [-1, 1] (default off)")
    p.add_argument("--dtype", default="float64", choices=("float64", "float32"),
                   help="ONNX input, weight and compute type (default float64; C always has "
                        "both)")
    p.add_argument("--no-verify", action="store_true",
                   help="skip the check against the numpy forward pass on 10 000 observations")


def _plant_args(args: argparse.Namespace):
    """The vehicle of ``--vehicle`` and ``--set``, None for a controller export; `InputError`
    for options that do not go together."""
    from ..common.validation import InputError

    if args.vehicle is None:
        if args.set:
            raise InputError(f"--set = {args.set[0]!r}: only with --vehicle (a plant FMU)")
        return None
    if args.format != "fmu":
        raise InputError(f"--vehicle = {args.vehicle!r}: only with --format fmu (a plant FMU)")
    if args.controller is not None:
        raise InputError(f"--controller = {args.controller!r} with --vehicle: export a "
                         "controller or a plant, not both")
    from ..vehicle.registry import VEHICLES, make_vehicle

    if str(args.vehicle).strip().lower() not in VEHICLES:
        raise InputError(f"--vehicle = {args.vehicle!r}: must be one of {', '.join(VEHICLES)}")
    return plant_from_args(make_vehicle(args.vehicle), args.set)


def run(args: argparse.Namespace) -> int:
    vehicle = _plant_args(args)
    args.controller = "pretrained" if args.controller is None else args.controller
    if args.name is None:
        args.name = "policy" if vehicle is None else "plant"
    if args.format == "fmu":
        from ..export.fmu_bundle import export_fmu, export_plant

        if not args.normalise or args.dtype != "float64":
            from ..common.validation import InputError

            raise InputError("--no-normalise and --dtype float32 do not apply to --format fmu "
                             "(its inputs are SI, its arithmetic float64)")

        if vehicle is not None:
            from ..export.spec import check_name

            check_name(args.name)
            res = export_plant(vehicle, args.out, args.name, verify=not args.no_verify)
        else:
            res = export_fmu(args.controller, args.out, args.name, verify=not args.no_verify)
        print("\n".join(res.report()[1:]))
        print_written([(res.path, f"fmu, {res.size} bytes")])
        if not res.passed:
            print("suspensionlab export: error: the FMU failed its check (see above)",
                  file=sys.stderr)
        return 0 if res.passed else 1
    if args.format == "onnx":
        try:
            import onnx  # noqa: F401
        except ImportError as exc:
            from ..common.validation import InputError

            raise InputError("--format onnx needs the onnx package: pip install "
                             "'suspensionlab[export]'") from exc
    from ..export.bundle import export_policy
    from ..export.spec import ExportOptions

    command = " ".join(shlex.quote(a) for a in [
        "suspensionlab", "export", "--controller", args.controller, "--format", args.format,
        "--out",
        args.out, "--name", args.name, "--normalise" if args.normalise else "--no-normalise",
        "--actuator-map" if args.actuator_map else "--no-actuator-map", "--dtype", args.dtype,
        *(["--no-verify"] if args.no_verify else [])])
    res = export_policy(args.controller, args.format, args.out, args.name,
                        ExportOptions(normalise=args.normalise, actuator_map=args.actuator_map),
                        args.dtype, verify=not args.no_verify, command=command)
    ver = res.manifest["verification"]
    if ver is None:
        print("verification: skipped (--no-verify)")
    elif "skipped" in ver:
        print(f"verification: skipped ({ver['skipped']})")
    else:
        for key, v in ver.items():
            if isinstance(v, dict):
                print(f"verification {key}: max |export − numpy| = {v['max_abs_error']:.3g} "
                      f"(inside {v['max_abs_error_inside']:.3g}, outside "
                      f"{v['max_abs_error_outside']:.3g}) on {v['observations']} observations, "
                      f"tolerance {v['tolerance_rule']}: {'ok' if v['passed'] else 'FAILED'}")
    print_written((path, role) for role, path in res.files.items())
    if not res.passed:
        print("suspensionlab export: error: the export does not match the numpy forward pass "
              "(see the manifest's verification)", file=sys.stderr)
        return 1
    return 0


COMMANDS = {"export": ("export a learned policy as ONNX or dependency-free C, with a manifest, "
                       "or a controller or a vehicle plant as an FMU",
                       add_arguments, run)}
