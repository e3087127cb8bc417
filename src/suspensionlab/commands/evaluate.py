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
from .options import (
    add_controller,
    add_figures,
    add_json,
    add_k,
    add_out,
    add_progress,
    add_protocol,
    add_road_set,
    add_seed,
    print_written,
    road_set,
)


def load_controller(spec: str):
    """Any controller by name ("pretrained", "passive", "lqr", ...) or a policy file path."""
    from ..controllers.registry import make_controller

    return make_controller(spec)


def _evaluate_and_write(controller, policy: str, protocol: str, k: int | None,
                        json_path: str | None, figures: str | None, vehicle=None,
                        progress: bool = True, seed: int | None = 0,
                        command: str | None = None, roads: str = "test") -> list[str]:
    """Evaluate on road set `roads`, print the report, write the figures and the JSON
    (recording `command`, the command line that asked for it); the files written."""
    from ..evaluation.report import format_report, to_json, write_figures, write_json
    from ..evaluation.runner import evaluate

    result = evaluate(controller, protocol, k, progress=progress, vehicle=vehicle, seed=seed,
                      roads=roads)
    print(format_report(result))
    written = {}
    if figures:
        written = write_figures(result, figures)
    fig_paths = {name: str(Path(figures) / f) for name, f in written.items()}
    if json_path:
        write_json(to_json(result, policy=policy, figures=fig_paths, command=command),
                   json_path)
    return [*([json_path] if json_path else []), *fig_paths.values()]


def _robustness_and_write(controller, policy: str, k: int | None, json_path: str | None,
                          figures: str | None, vehicle=None, progress: bool = True,
                          seed: int | None = 0, command: str | None = None,
                          roads: str = "test") -> list[str]:
    """The robustness grid on road set `roads`: print its table, write its figure and JSON
    (recording `command`); the files written."""
    from ..evaluation.report import write_json
    from ..evaluation.robustness import evaluate_robustness
    from ..evaluation.robustness_report import (
        format_robustness,
        robustness_json,
        write_robustness_figure,
    )

    result = evaluate_robustness(controller, k, vehicle, seed=seed, progress=progress,
                                 roads=roads)
    print(format_robustness(result))
    figure = None
    if figures:
        figure = str(write_robustness_figure(result, Path(figures) / "robustness.png"))
    if json_path:
        write_json(robustness_json(result, policy=policy, figure=figure, command=command),
                   json_path)
    return [*([json_path] if json_path else []), *([figure] if figure else [])]


def add_evaluate_arguments(p: argparse.ArgumentParser) -> None:
    from ..evaluation.defaults import DEFAULT_K

    add_controller(p, "pretrained | passive | a classic law (skyhook, lqr, ...) | PATH "
                      "(.safetensors policy file or the authors' actor state_dict .pt) "
                      "(default pretrained)", default="pretrained", deprecated=("--policy",))
    add_protocol(p, "paper: the seed's 3 scenarios; standard: ISO A–E × 10/20/30 m/s + "
                    "humps; robustness: actuator delay and lag, sensor noise, sprung "
                    "mass one at a time on ISO E and ISO C at 20 m/s")
    add_k(p, f"runs per scenario (default {DEFAULT_K['paper']} paper, "
             f"{DEFAULT_K['standard']} standard, {DEFAULT_K['robustness']} robustness)")
    add_seed(p, "seed of each run's controller reset (stochastic controllers; the roads are "
                "the road set's, --road-set) (default 0)")
    add_road_set(p)
    add_out(p, "output folder: evaluation_<protocol>.json and figures/, as reproduce writes "
               "them (--json and --figures name either elsewhere)", metavar="DIR")
    add_json(p, "write every metric to this JSON file")
    add_figures(p, "write the six-panel figure of each scenario (PNG) to this folder "
                   "(robustness: its degradation curves, robustness.png)")
    add_vehicle_argument(p)
    add_progress(p)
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
    from ..common.limits import require_seed

    _check_k(args.k)
    require_seed(args.seed, "--seed")
    roads = road_set(args)
    json_path, figures = args.json, args.figures
    json_field, figures_field = "--json", "--figures"
    if args.out is not None:
        check_output_folder(args.out, "--out")
        if json_path is None:
            json_path = str(Path(args.out) / f"evaluation_{args.protocol}.json")
            json_field = f"--out (its evaluation_{args.protocol}.json)"
        if figures is None:
            figures, figures_field = str(Path(args.out) / "figures"), "--out (its figures/)"
    _check_outputs(json_path, figures, json_field, figures_field)
    from ..controllers.previewed import note_unused_preview, with_preview
    from ..controllers.registry import make_controller
    from ..vehicle.registry import make_vehicle

    vehicle = make_vehicle(args.vehicle)
    preview = preview_from_args(args)
    plain = make_controller(args.controller, vehicle=vehicle)
    note_unused_preview(preview, [plain], f"--controller {args.controller}")
    controller = with_preview(plain, preview)
    progress = not args.no_progress
    if args.protocol == "robustness":
        written = _robustness_and_write(controller, args.controller, args.k, json_path,
                                        figures, vehicle, progress, args.seed,
                                        command_line("evaluate"), roads)
    else:
        written = _evaluate_and_write(controller, args.controller, args.protocol, args.k,
                                      json_path, figures, vehicle, progress, args.seed,
                                      command_line("evaluate"), roads)
    print_written(written)
    return 0


def add_reproduce_arguments(p: argparse.ArgumentParser) -> None:
    from ..evaluation.defaults import DEFAULT_K

    add_out(p, "output folder: evaluation_paper.json and figures/ (default results)",
            default="results", metavar="DIR")
    add_k(p, f"runs per scenario (default {DEFAULT_K['paper']}, the seed's K)",
          default=DEFAULT_K["paper"])
    add_progress(p)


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
              "evaluate --controller PATH`.", file=sys.stderr)
        print("NOTICE: no pretrained policy shipped; this table is passive vs passive.")
        from ..controllers.base import Passive

        policy, controller = "passive", Passive()
    out = Path(args.out)
    written = _evaluate_and_write(controller, policy, "paper", args.k,
                                  str(out / "evaluation_paper.json"), str(out / "figures"),
                                  progress=not args.no_progress,
                                  command=command_line("reproduce"))
    print(f"reproduce finished in {time.perf_counter() - start:.1f} s")
    print_written(written)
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
