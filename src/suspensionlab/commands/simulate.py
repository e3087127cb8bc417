"""`suspensionlab simulate`: one controller on one road, record and six-panel figure."""

from __future__ import annotations

import argparse

from ..common.files import check_output_file
from ..common.limits import require_memory, require_seed
from ..common.validation import InputError, require, require_positive
from . import (
    add_plant_argument,
    add_preview_arguments,
    add_vehicle_argument,
    plant_from_args,
    preview_from_args,
)
from .options import add_controller, add_figures, add_out, add_seed, figure_file, print_written

DEFAULT_SUBSTEPS = 10
"""Road samples per control step outside the paper's roads (1 kHz at dt = 0.01 s)."""
ROAD_DX = 0.05
"""Spatial step of the generated roads (`iso8608_road`'s default) [m], for the size estimate."""
FIGURE_NAME = "simulate.png"
"""The figure's name when ``--figures`` is a folder."""


def memory_estimate(steps: float, substeps: float, road_samples: float) -> float:
    """Bytes a simulate run allocates, generously: the road (profile and its FFT, ~8
    float64 per sample), the integrator's road inputs (~4 per sample) and the record
    (~32 signals per control step)."""
    return 8.0 * (8.0 * road_samples + 4.0 * (steps * substeps + 1) + 32.0 * steps)


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..roads.paper_grid import PAPER_DT

    p.add_argument("--road", default="iso:C",
                   help="iso:A..H, paper:A..F, hump, multihump, bump, pothole, step, csv:PATH")
    p.add_argument("--speed", type=float, default=None,
                   help="vehicle speed [m/s] (default 20; the paper's roads are at 1 m/s)")
    p.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    p.add_argument("--dt", type=float, default=PAPER_DT, help="control step [s]")
    p.add_argument("--substeps", type=int, default=None,
                   help=f"road samples per control step (default 1 on paper roads, "
                        f"{DEFAULT_SUBSTEPS} elsewhere)")
    add_controller(p, "passive, a classic law (skyhook, lqr, ...), pretrained, or a policy "
                      "file path (default passive)")
    add_seed(p, "seed of the random road (default 0)")
    add_out(p, "write the record to this .npz", metavar="FILE.npz")
    add_figures(p, f"write the figure to this .png, or to {FIGURE_NAME} in this folder (an "
                   "existing one, or a path ending in /): the seed's six panels for the "
                   "quarter car; heave, pitch, roll and corner deflections for a car",
                deprecated=("--plot",))
    add_vehicle_argument(p)
    add_plant_argument(p)
    add_preview_arguments(p)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..roads.paper import PAPER_SPEED
    from ..roads.presets import is_paper_spec, road_from_spec
    from ..rollout.simulate import simulate

    require_positive(args.duration, "--duration")
    require_positive(args.dt, "--dt")
    require_seed(args.seed, "--seed")
    from ..vehicle.registry import make_vehicle

    vehicle = plant_from_args(make_vehicle(args.vehicle), args.set)
    figure = None if args.figures is None else figure_file(args.figures, FIGURE_NAME)
    require(not (figure and getattr(vehicle, "force_max", None)), "--figures", args.figures,
            "no figure with the force actuator (the six panels show c_a and k_a); use --out")
    paper = is_paper_spec(args.road)
    speed = args.speed if args.speed is not None else (PAPER_SPEED if paper else 20.0)
    require_positive(speed, "--speed")
    require(not paper or speed == PAPER_SPEED, "--speed", speed,
            f"{PAPER_SPEED} m/s on the paper's roads ({args.road})")
    substeps = args.substeps if args.substeps is not None else (1 if paper else DEFAULT_SUBSTEPS)
    require(substeps >= 1, "--substeps", substeps, ">= 1")
    n_steps = args.duration / args.dt
    require(n_steps >= 0.5, "--duration", args.duration, f">= --dt ({args.dt})")
    generated = not paper and not args.road.strip().lower().startswith("csv:")
    road_samples = (speed * args.duration + 1.0) / ROAD_DX if generated else 0.0
    need = memory_estimate(n_steps, substeps, road_samples)
    require_memory(need, f"--duration {args.duration:g} s at --dt {args.dt:g} s "
                         f"({n_steps:.4g} steps) × --substeps {substeps} road samples, "
                         f"--speed {speed:g} m/s ({road_samples:.4g} road samples)")
    steps = int(round(n_steps))
    for path, field in ((args.out, "--out"), (figure, "--figures")):
        if path is not None:
            check_output_file(path, field)
    if figure is not None:
        from ..evaluation.plots import check_figure_path

        check_figure_path(figure, "--figures")
    from ..actuation.preview import PreviewModel
    from ..controllers.previewed import note_unused_preview, with_preview
    from ..rollout.observations import preview_length

    preview = preview_from_args(args)
    plain = _controller(args.controller, vehicle)
    note_unused_preview(preview, [plain], f"--controller {args.controller}")
    controller = with_preview(plain, preview)
    n_ahead = preview_length(controller.observation)
    ahead = (preview or PreviewModel()).distances(n_ahead, args.dt, speed)
    look = float(ahead[-1]) if n_ahead else 0.0        # the road also covers the preview
    try:
        road = road_from_spec(args.road, np.random.default_rng(args.seed),
                              length=speed * args.duration + 1.0 + look)
    except InputError as exc:
        raise InputError(f"--road {args.road}: {exc}") from None
    rec = simulate(vehicle, road, controller, dt=args.dt, steps=steps, speed=speed,
                   substeps=substeps)
    bad = ~np.isfinite(rec.a_b).reshape(*rec.a_b.shape[:2], -1).all(axis=(0, 2))  # per step
    if bad.any():
        at = int(np.argmax(bad))
        raise InputError(f"the simulation diverged: the state is not finite from step {at} "
                         f"(t = {at * args.dt:g} s) with --dt {args.dt:g} s and --substeps "
                         f"{substeps}" + (f" and --set {' '.join(args.set)}" if args.set else "")
                         + "; the plant is too stiff for the step (more --substeps) or not "
                         "physical")
    from ..evaluation.metrics import metrics

    values = metrics(rec, vehicle)
    print(f"{vehicle.name} car on road {road.name}, {speed:g} m/s, {steps} steps of "
          f"{args.dt:g} s, controller {controller.name}")
    print(f"RMS body acceleration {values['rms_a_b']:.4f} m/s² (true time), max |deflection| "
          f"{values['max_abs_deflection'] * 1000:.2f} mm, mean |body velocity| "
          f"{values['mean_abs_v_b']:.4f} m/s")
    written = []
    if args.out:
        rec.save_npz(args.out)
        written.append(args.out)
    if figure:
        title = f"{controller.name} on {road.name}"
        if vehicle.n_corners == 1:
            from ..evaluation.plots import six_panel
            six_panel([rec], [controller.name], figure, title=title)
        else:
            from ..evaluation.plots import car_panels
            car_panels([rec], [controller.name], figure, vehicle, title=title)
        written.append(figure)
    print_written(written)
    return 0


def _controller(name: str, vehicle):
    from ..controllers.registry import make_controller

    return make_controller(name, vehicle=vehicle)


COMMANDS = {"simulate": ("simulate one controller on one road", add_arguments, run)}
