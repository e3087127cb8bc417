"""`suspensionlab evaluate` and `suspensionlab reproduce` (the main job, `make demo`).

No torch or matplotlib at import: the authors' .pt format needs torch only to
read the file, figures need matplotlib only when written.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..common.files import check_output_file, check_output_folder
from ..common.provenance import command_line
from ..common.validation import require
from . import add_preview_arguments, add_vehicle_argument, preview_from_args


def load_controller(spec: str):
    """Any controller by name ("pretrained", "passive", "lqr", ...) or a policy file path."""
    from ..controllers.registry import make_controller

    return make_controller(spec)


def _evaluate_and_write(controller, policy: str, protocol: str, k: int | None,
                        json_path: str | None, figures: str | None, vehicle=None,
                        command: str | None = None) -> None:
    from ..evaluation.report import format_report, to_json, write_figures, write_json
    from ..evaluation.runner import evaluate

    result = evaluate(controller, protocol, k, progress=True, vehicle=vehicle)
    print(format_report(result))
    written = {}
    if figures:
        written = write_figures(result, figures)
        print(f"\nfigures written to {figures}/ ({len(written)} PNG)")
    if json_path:
        fig_paths = {name: str(Path(figures) / f) for name, f in written.items()}
        write_json(to_json(result, policy=policy, figures=fig_paths, command=command),
                   json_path)
        print(f"JSON written to {json_path}")


def _robustness_and_write(controller, policy: str, k: int | None, json_path: str | None,
                          figures: str | None, vehicle=None, command: str | None = None
                          ) -> None:
    from ..evaluation.report import write_json
    from ..evaluation.robustness import evaluate_robustness
    from ..evaluation.robustness_report import (
        format_robustness,
        robustness_json,
        write_robustness_figure,
    )

    result = evaluate_robustness(controller, k, vehicle, progress=True)
    print(format_robustness(result))
    figure = None
    if figures:
        figure = str(write_robustness_figure(result, Path(figures) / "robustness.png"))
        print(f"\nfigure written to {figure}")
    if json_path:
        write_json(robustness_json(result, policy=policy, figure=figure, command=command),
                   json_path)
        print(f"JSON written to {json_path}")


def add_evaluate_arguments(p: argparse.ArgumentParser) -> None:
    from ..evaluation.defaults import ALL_PROTOCOLS, DEFAULT_K

    p.add_argument("--policy", default="pretrained",
                   help="pretrained | passive | a classic law (skyhook, lqr, ...) | PATH "
                        "(.safetensors policy file or the authors' actor state_dict .pt)")
    p.add_argument("--protocol", default="paper", choices=ALL_PROTOCOLS,
                   help="paper: the seed's 3 scenarios; standard: ISO A–E × 10/20/30 m/s + "
                        "humps; robustness: actuator delay and lag, sensor noise, sprung "
                        "mass one at a time on ISO E and ISO C at 20 m/s")
    p.add_argument("--k", type=int, default=None,
                   help=f"runs per scenario (default {DEFAULT_K['paper']} paper, "
                        f"{DEFAULT_K['standard']} standard, {DEFAULT_K['robustness']} "
                        "robustness)")
    p.add_argument("--json", default=None, help="write every metric to this JSON file")
    p.add_argument("--figures", default=None,
                   help="write the six-panel figure of each scenario (PNG) to this folder "
                        "(robustness: its degradation curves, robustness.png)")
    add_vehicle_argument(p)
    add_preview_arguments(p)


def _check_outputs(json_path: str | None, figures: str | None, json_field: str = "--json",
                   figures_field: str = "--figures") -> None:
    """Before any computation: the JSON file and the figure folder can be written (the
    messages name the option they came from)."""
    if json_path is not None:
        check_output_file(json_path, json_field)
    if figures is not None:
        check_output_folder(figures, figures_field)


def run_evaluate(args: argparse.Namespace) -> int:
    _check_k(args.k)
    _check_outputs(args.json, args.figures)
    from ..controllers.previewed import note_unused_preview, with_preview
    from ..controllers.registry import make_controller
    from ..vehicle.registry import make_vehicle

    vehicle = make_vehicle(args.vehicle)
    preview = preview_from_args(args)
    plain = make_controller(args.policy, vehicle=vehicle)
    note_unused_preview(preview, [plain], f"--policy {args.policy}")
    controller = with_preview(plain, preview)
    if args.protocol == "robustness":
        _robustness_and_write(controller, args.policy, args.k, args.json, args.figures,
                              vehicle, command_line("evaluate"))
        return 0
    _evaluate_and_write(controller, args.policy, args.protocol, args.k, args.json, args.figures,
                        vehicle, command_line("evaluate"))
    return 0


def add_reproduce_arguments(p: argparse.ArgumentParser) -> None:
    from ..evaluation.defaults import DEFAULT_K

    p.add_argument("--out", default="results", help="output folder (default results)")
    p.add_argument("--k", type=int, default=DEFAULT_K["paper"],
                   help=f"runs per scenario (default {DEFAULT_K['paper']}, the seed's K)")


def run_reproduce(args: argparse.Namespace) -> int:
    _check_k(args.k)
    check_output_folder(args.out, "--out")
    _check_outputs(str(Path(args.out) / "evaluation_paper.json"), str(Path(args.out) / "figures"),
                   "--out (its evaluation_paper.json)", "--out (its figures/)")
    start = time.perf_counter()
    policy = "pretrained"
    try:
        controller = load_controller(policy)
    except FileNotFoundError as exc:
        print(f"NOTICE: {exc}; evaluating the passive suspension instead (all changes are 0 %). "
              "Train one with `suspensionlab train` or pass a policy to `suspensionlab "
              "evaluate --policy PATH`.", file=sys.stderr)
        print("NOTICE: no pretrained policy shipped; this table is passive vs passive.")
        from ..controllers.base import Passive

        policy, controller = "passive", Passive()
    out = Path(args.out)
    _evaluate_and_write(controller, policy, "paper", args.k, str(out / "evaluation_paper.json"),
                        str(out / "figures"), command=command_line("reproduce"))
    print(f"reproduce finished in {time.perf_counter() - start:.1f} s")
    return 0


def _check_k(k: int | None) -> None:
    from ..evaluation.defaults import MAX_K

    if k is not None:
        require(1 <= k <= MAX_K, "--k", k, f"an integer in 1..{MAX_K}")


COMMANDS = {
    "evaluate": ("evaluate a controller or policy against passive on the paper's, the "
                 "standard or the robustness protocol",
                 add_evaluate_arguments, run_evaluate),
    "reproduce": ("reproduce the seed's Table II with the shipped pretrained policy",
                  add_reproduce_arguments, run_reproduce),
}
