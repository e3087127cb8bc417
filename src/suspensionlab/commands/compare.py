"""`suspensionlab compare`: many controllers and the road-aware optimum on one protocol."""

from __future__ import annotations

import argparse
import time

from ..common.files import check_output_file, check_output_folder
from ..common.validation import require
from . import add_preview_arguments, add_vehicle_argument, preview_from_args


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..controllers.names import CONTROLLER_NAMES
    from ..evaluation.defaults import (
        ALL_PROTOCOLS,
        DEFAULT_FIGURE_SCENARIOS,
        DEFAULT_K,
        DEFAULT_ORACLE_OBJECTIVES,
    )

    add_vehicle_argument(p, "; 'all' then means every law a car has")
    p.add_argument("--protocol", default="paper", choices=ALL_PROTOCOLS,
                   help="paper: the seed's 3 scenarios; standard: ISO A–E × 10/20/30 m/s + "
                        "humps; robustness: the robustness grid (no oracle rows)")
    p.add_argument("--controllers", default="all",
                   help="comma-separated: " + ", ".join(CONTROLLER_NAMES) + ", PATH, oracle "
                        "(= oracle:v_b,oracle:a_b), oracle:mix:W, all (default)")
    p.add_argument("--k", type=int, default=None,
                   help=f"runs per scenario (default {DEFAULT_K['paper']} paper, "
                        f"{DEFAULT_K['standard']} standard, {DEFAULT_K['robustness']} "
                        "robustness)")
    p.add_argument("--json", default=None, help="write the comparison to this JSON file")
    p.add_argument("--figure", default=None,
                   help="write the trade-off figure to this PNG (robustness: the heat map "
                        "of controllers × conditions)")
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
    p.add_argument("--oracle-cache", default="results/oracle",
                   help="oracle cache folder (default results/oracle)")
    p.add_argument("--no-oracle-cache", action="store_true", help="do not read or write it")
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
    for path, field in ((args.json, "--json"), (args.figure, "--figure")):
        if path is not None:
            check_output_file(path, field)
    if args.figure is not None:
        from ..evaluation.plots import check_figure_path

        check_figure_path(args.figure, "--figure")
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
    if not args.no_oracle_cache and any(str(n).startswith("oracle") for n in names):
        check_output_folder(args.oracle_cache, "--oracle-cache")
        since = time.time()
        when_interrupted(lambda: _kept(args.oracle_cache, since))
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
    start = time.perf_counter()
    comp = compare(names, args.protocol, args.k, vehicle=vehicle, oracle_config=oracle_kw,
                   cache_dir=None if args.no_oracle_cache else args.oracle_cache, progress=True,
                   preview=preview)
    print(format_comparison(comp))
    if args.json:
        from ..evaluation.report import write_json

        write_json(comparison_json(comp), args.json)
        print(f"\nJSON written to {args.json}")
    if args.figure:
        tradeoff_figure(comp, args.figure, fig_names)
        print(f"figure written to {args.figure}")
    print(f"compare finished in {time.perf_counter() - start:.1f} s")
    return 0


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
        vehicle, progress=True)
    print(format_robustness_comparison(results))
    figure = None
    if args.figure:
        figure = str(write_robustness_heatmap(results, args.figure))
    if args.json:
        write_json(robustness_comparison_json(results, figure), args.json)
        print(f"\nJSON written to {args.json}")
    if figure:
        print(f"figure written to {figure}")
    print(f"compare finished in {time.perf_counter() - start:.1f} s")
    return 0


COMMANDS = {"compare": ("compare controllers and the road-aware optimum (best found) on one "
                        "protocol", add_arguments, run)}
