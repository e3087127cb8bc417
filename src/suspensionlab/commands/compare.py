"""`suspensionlab compare`: many controllers and the road-aware optimum on one protocol."""

from __future__ import annotations

import argparse
import time

from ..common.files import check_output_file, check_output_folder
from ..common.provenance import command_line
from ..common.validation import require
from . import add_preview_arguments, add_vehicle_argument, preview_from_args
from .options import (
    add_cache,
    add_controllers,
    add_figures,
    add_json,
    add_k,
    add_out,
    add_progress,
    add_protocol,
    add_road_set,
    cache_dir,
    figure_file,
    print_cache,
    print_written,
    road_set,
)

TRADEOFF_FIGURE = "tradeoff.png"
"""The trade-off figure's name when ``--figures`` is a folder (``--out DIR``: DIR/figures/)."""
HEATMAP_FIGURE = "robustness_heatmap.png"
"""The robustness heat map's name when ``--figures`` is a folder."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..controllers.names import CONTROLLER_NAMES
    from ..evaluation.defaults import (
        DEFAULT_FIGURE_SCENARIOS,
        DEFAULT_K,
        DEFAULT_ORACLE_OBJECTIVES,
    )

    add_vehicle_argument(p, "; 'all' then means every law a car has")
    add_protocol(p, "paper: the seed's 3 scenarios; standard: ISO A–E × 10/20/30 m/s + "
                    "humps; robustness: the robustness grid (no oracle rows)")
    add_controllers(p, "comma-separated: " + ", ".join(CONTROLLER_NAMES) + ", PATH, oracle "
                       "(= oracle:v_b,oracle:a_b), oracle:mix:W, all (default)")
    add_k(p, f"runs per scenario (default {DEFAULT_K['paper']} paper, "
             f"{DEFAULT_K['standard']} standard, {DEFAULT_K['robustness']} robustness)")
    add_road_set(p)
    add_out(p, "output folder: comparison_<protocol>.json and figures/" + TRADEOFF_FIGURE
               + f" (robustness: figures/{HEATMAP_FIGURE}); --json and --figures name "
               "either elsewhere", metavar="DIR")
    add_json(p, "write the comparison to this JSON file")
    add_figures(p, "write the trade-off figure to this PNG, or to " + TRADEOFF_FIGURE
                   + " in this folder (an existing one, or a path ending in /); robustness: "
                   f"the heat map of controllers × conditions ({HEATMAP_FIGURE})",
                deprecated=("--figure",))
    p.add_argument("--figure-scenarios", default=None,
                   help="comma-separated scenario names for the figure (default: "
                        + "; ".join(f"{k}: {','.join(v)}"
                                    for k, v in DEFAULT_FIGURE_SCENARIOS.items()) + ")")
    p.add_argument("--oracle-objectives", default=",".join(DEFAULT_ORACLE_OBJECTIVES),
                   help="objectives that `oracle` expands to: v_b, a_b, mix:W")
    p.add_argument("--oracle-iterations", type=int, default=None,
                   help="L-BFGS-B iterations per continuation stage and start of the "
                        "road-aware optimum (default 150 paper; standard 100, the exact stage 30, "
                        "memory 10)")
    p.add_argument("--oracle-restarts", type=int, default=None,
                   help="restarts of the Adam method only (OracleConfig(method='adam'))")
    add_cache(p, "road-aware optimum's (oracle)", deprecated=("--oracle-cache",),
              deprecated_off=("--no-oracle-cache",))
    add_progress(p, "the bar and the oracle's lines")
    add_preview_arguments(p)


def _kept(cache: str | None, since: float) -> str:
    """What an interrupted compare keeps (`common.interrupts`): the road-aware optimum's
    scenarios it cached, which the next run reads back."""
    from pathlib import Path

    from ..common.interrupts import NOTHING_KEPT

    if cache is None or not Path(cache).is_dir():
        return NOTHING_KEPT
    new = [p for p in Path(cache).iterdir() if p.is_file() and p.suffix == ".npz"
           and p.stat().st_mtime >= since]
    if not new:
        return NOTHING_KEPT
    return (f"kept {len(new)} optimised scenario(s) of the road-aware optimum in {cache} "
            "(read back by the next run); run it again to continue")


def run(args: argparse.Namespace) -> int:
    from ..common.interrupts import when_interrupted
    from ..evaluation.compare import (
        check_objective,
        compare,
        comparison_json,
        format_comparison,
        parse_controllers,
        tradeoff_figure,
    )

    if args.k is not None:
        require(args.k >= 1, "--k", args.k, "an integer >= 1")
    args.road_set = road_set(args)
    _outputs(args)
    for path, field in ((args.json, args.json_field), (args.figure_path, args.figure_field)):
        if path is not None:
            check_output_file(path, field)
    if args.figure_path is not None:
        from ..evaluation.plots import check_figure_path

        check_figure_path(args.figure_path, args.figure_field)
    objectives = [o.strip() for o in args.oracle_objectives.split(",") if o.strip()]
    require(bool(objectives), "--oracle-objectives", args.oracle_objectives,
            "one or more comma-separated objectives: v_b, a_b, mix:W")
    for o in objectives:
        check_objective(o)
    from ..vehicle.registry import make_vehicle

    vehicle = make_vehicle(args.vehicle)
    preview = preview_from_args(args)
    fmu = getattr(vehicle, "fmu_map", None) is not None     # no oracle: not our equations
    names = parse_controllers(args.controllers, () if fmu else objectives,
                              car=vehicle.n_corners > 1)
    cache = cache_dir(args) if any(str(n).startswith("oracle") for n in names) else None
    if cache is not None:
        cached_since = time.time()
        when_interrupted(lambda: _kept(cache, cached_since))
    oracle_kw = {}
    if args.oracle_iterations is not None:
        require(args.oracle_iterations >= 1, "--oracle-iterations", args.oracle_iterations,
                ">= 1")
        oracle_kw["iterations"] = args.oracle_iterations
    if args.oracle_restarts is not None:
        require(args.oracle_restarts >= 1, "--oracle-restarts", args.oracle_restarts, ">= 1")
        oracle_kw["restarts"] = args.oracle_restarts
    if args.protocol == "robustness":
        return _run_robustness(args, names, vehicle)
    fig_names = None
    if args.figure_scenarios:
        from ..evaluation.protocols import scenarios

        fig_names = [n.strip() for n in args.figure_scenarios.split(",") if n.strip()]
        known = [sc.name for sc in scenarios(args.protocol, 1)]
        bad = [n for n in fig_names if n not in known]
        require(not bad, "--figure-scenarios", ",".join(bad),
                f"scenario names of protocol {args.protocol}: {', '.join(known)}")
    start, since = time.perf_counter(), time.time()
    comp = compare(names, args.protocol, args.k, vehicle=vehicle, oracle_config=oracle_kw,
                   cache_dir=cache, progress=not args.no_progress, preview=preview,
                   roads=args.road_set)
    print(format_comparison(comp))
    if args.json:
        from ..evaluation.report import write_json

        write_json(comparison_json(comp, command_line("compare")), args.json)
    if args.figure_path:
        tradeoff_figure(comp, args.figure_path, fig_names)
    print(f"compare finished in {time.perf_counter() - start:.1f} s")
    print_written([p for p in (args.json, args.figure_path) if p])
    print_cache(cache, since)
    return 0


def _outputs(args: argparse.Namespace) -> None:
    """Set ``args.json`` and ``args.figure_path`` (the figure file) from --out, --json and
    --figures, with the option each came from (for the messages)."""
    from pathlib import Path

    robust = args.protocol == "robustness"
    name = HEATMAP_FIGURE if robust else TRADEOFF_FIGURE
    args.json_field, args.figure_field = "--json", "--figures"
    args.figure_path = None if args.figures is None else figure_file(args.figures, name)
    if args.out is not None:
        check_output_folder(args.out, "--out")
        if args.json is None:
            args.json = str(Path(args.out) / f"comparison_{args.protocol}.json")
            args.json_field = f"--out (its comparison_{args.protocol}.json)"
        if args.figure_path is None:
            args.figure_path = str(Path(args.out) / "figures" / name)
            args.figure_field = f"--out (its figures/{name})"


def _run_robustness(args: argparse.Namespace, names: list[str], vehicle) -> int:
    """`compare --protocol robustness`: every controller over the robustness grid (each
    preview controller with the ``--preview-*`` sensor)."""
    from ..controllers.previewed import with_preview
    from ..controllers.registry import make_controller
    from ..evaluation.report import write_json
    from ..evaluation.robustness import evaluate_robustness_many
    from ..evaluation.robustness_report import (
        format_robustness_comparison,
        robustness_comparison_json,
        write_robustness_heatmap,
    )

    oracle = [n for n in names if str(n).startswith("oracle")]
    require(not oracle, "--controllers", ",".join(oracle),
            "causal controllers for --protocol robustness (the road-aware optimum is "
            "computed for the nominal car only)")
    start = time.perf_counter()
    preview = preview_from_args(args)
    results = evaluate_robustness_many(
        [with_preview(make_controller(n, vehicle=vehicle), preview) for n in names], args.k,
        vehicle, progress=not args.no_progress, roads=args.road_set)
    print(format_robustness_comparison(results))
    figure = None
    if args.figure_path:
        figure = str(write_robustness_heatmap(results, args.figure_path))
    if args.json:
        write_json(robustness_comparison_json(results, figure, command_line("compare")),
                   args.json)
    print(f"compare finished in {time.perf_counter() - start:.1f} s")
    print_written([p for p in (args.json, figure) if p])
    return 0


COMMANDS = {"compare": ("compare controllers and the road-aware optimum (best found) on one "
                        "protocol", add_arguments, run)}
