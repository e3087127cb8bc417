"""The command layer: one module per CLI command, each exposing
``COMMANDS = {name: (help, add_arguments, run)}``.

Modules import nothing heavy (torch, matplotlib, numba) at module level, so
that ``suspensionlab --help`` stays fast; `cli.py` lists them.
"""


def add_vehicle_argument(p, extra: str = "") -> None:
    """The ``--vehicle quarter|half|full`` option of the commands that simulate."""
    p.add_argument("--vehicle", default="quarter",
                   help="quarter (the seed's), half (4 DOF) or full (7 DOF); the classic laws "
                        "act per corner on a car" + extra + " (default quarter)")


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
