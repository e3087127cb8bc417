"""`suspensionlab frontier`: the comfort frontier of every family, with and without preview.

Resumable: each point's metrics are written to ``<out>/points/`` as soon as known and
read back on the next run (`evaluation.frontier`); DDPG points are trained policies in
``--train-dir`` (``--train`` trains the missing ones of the grid first).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..common.files import check_output_folder
from ..common.validation import require
from .options import (
    add_cache,
    add_k,
    add_out,
    add_progress,
    cache_dir,
    new_files,
    print_cache,
    print_written,
    written_since,
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_out(p, "output folder: frontier.json, frontier.txt, frontier.md, table_ii.md, "
               "frontier.png, frontier_<scenario>.png and the per-point cache points/ "
               "(default results/frontier)", default="results/frontier", metavar="DIR")
    add_k(p, "roads per scenario (default 50, the seed's; --quick: 2)")
    p.add_argument("--quick", action="store_true",
                   help="the fast subset: horizons 0, 0.25, 0.5 s, two LQR weights, MPC at "
                        "0.25 s, the optimum at W = 0.5 and 1, K = 2 (about a minute; "
                        "--train: seed 0, w_a 0.01)")
    p.add_argument("--train-dir", default=None,
                   help="folder of DDPG runs ddpg_h<H>_wa<W>_s<SEED>/ (default <out>/train)")
    p.add_argument("--train", action="store_true",
                   help="first train the missing DDPG runs of the grid: seeds 0-4; causal at "
                        "w_a 0.01, 0.03, 0.1 (~75 CPU-s each on a quiet machine), preview at "
                        "0.1, 0.25, 0.5, 1 s with w_a 0.01 (100-260 CPU-s each)")
    p.add_argument("--no-oracle", action="store_true", help="leave out the road-aware optimum")
    p.add_argument("--only", default=None, metavar="IDS",
                   help="comma-separated point ids to run (e.g. mpc_h0.5,oracle_W1); the "
                        "tables then cover those and the cached ones asked for")
    p.add_argument("--exclude", default=None, metavar="IDS",
                   help="comma-separated point ids to leave out (e.g. mpc_h1,oracle_W0.5)")
    add_cache(p, "road-aware optimum's (oracle)", deprecated=("--oracle-cache",))
    add_progress(p, "the bars, the points and the trainings")


def _kept(out: Path, train_dir: Path, points=None) -> str:
    """What an interrupted frontier keeps (`common.interrupts`): the points it cached and
    the training runs it finished, which the same command reads back."""
    cached = ([p for p in points if (out / "points" / f"{p.id}.json").is_file()]
              if points is not None else [])
    trained = (sorted(train_dir.glob("*/summary.json")) if train_dir.is_dir() else [])
    parts = []
    if points is not None:
        parts.append(f"{len(cached)} of {len(points)} points in {out / 'points'}")
    if trained:
        parts.append(f"{len(trained)} finished training runs in {train_dir} (an interrupted "
                     "one resumes from its checkpoint)")
    if not parts:
        return "nothing kept; run it again"
    return f"kept {' and '.join(parts)}; run the same command again to continue"


def run(args: argparse.Namespace) -> int:
    from ..common.interrupts import when_interrupted
    from ..evaluation import frontier as fr
    from ..evaluation.report import write_json
    from ..sweep.frontier_runs import train_grid

    k = args.k if args.k is not None else (2 if args.quick else 50)
    require(k >= 1, "--k", k, "an integer >= 1")
    check_output_folder(args.out, "--out")
    out = Path(args.out)
    if args.train_dir is not None:
        require(bool(args.train_dir.strip()), "--train-dir", args.train_dir,
                "a folder of DDPG runs")
        if args.train:
            check_output_folder(args.train_dir, "--train-dir")
        else:
            require(Path(args.train_dir).is_dir(), "--train-dir", args.train_dir,
                    "an existing folder of DDPG runs (or --train to train them)")
    train_dir = Path(args.train_dir) if args.train_dir is not None else out / "train"
    progress = not args.no_progress
    cache = None if args.no_oracle else cache_dir(args)
    start, since = time.perf_counter(), time.time()
    when_interrupted(lambda: _kept(out, train_dir))
    if args.train:
        if args.quick:
            train_grid(train_dir, fr.QUICK_HORIZONS, fr.QUICK_DDPG_SEEDS,
                          fr.PREVIEW_DDPG_W_A, progress)
        else:
            train_grid(train_dir, fr.HORIZONS, fr.DDPG_SEEDS, fr.DDPG_W_A, progress,
                          preview_w_as=fr.PREVIEW_DDPG_W_A)
    points = fr.select(fr.plan(args.quick, train_dir, oracle=not args.no_oracle),
                       args.only, args.exclude)
    when_interrupted(lambda: _kept(out, train_dir, points))
    doc = fr.run(points, k, out, cache, progress)
    text = fr.format_frontier(doc) + "\n\n" + fr.format_table_ii(doc)
    print(text)
    write_json(doc, out / "frontier.json")
    from ..common.files import atomic_write_bytes

    atomic_write_bytes(out / "frontier.txt", (text + "\n").encode())
    atomic_write_bytes(out / "table_ii.md", (fr.table_ii_markdown(doc) + "\n").encode())
    atomic_write_bytes(out / "frontier.md", (fr.groups_markdown(doc) + "\n").encode())
    from ..evaluation.plots import frontier_figure

    frontier_figure(doc, out / "frontier.png")
    for sc in fr.SCENARIOS:
        frontier_figure(doc, out / f"frontier_{sc}.png", scenarios=(sc,))
    print(f"\nfrontier finished in {time.perf_counter() - start:.1f} s")
    print_written(_listed(p, since) for p in written_since(out, since))
    if args.train and not train_dir.resolve().is_relative_to(out.resolve()):
        print_written(_listed(p, since) for p in written_since(train_dir, since))
    if any(p.family == "road-aware optimum" for p in points):
        print_cache(cache, since)
    return 0


def _listed(path: Path, since: float):
    """A file as itself; a folder (points/, train/) with the count of its new files."""
    if path.is_dir():
        n = new_files(path, since)
        return path, f"{n} new file{'s' if n != 1 else ''}"
    return path


COMMANDS = {"frontier": ("the comfort frontier of every controller family, with and without "
                         "road preview, and the road-aware optimum", add_arguments, run)}
