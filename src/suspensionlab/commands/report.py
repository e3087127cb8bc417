"""`suspensionlab report`: one self-contained HTML file from evaluation and comparison JSON."""

from __future__ import annotations

import argparse

from .options import add_out, print_written


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("results", nargs="+", metavar="RESULTS",
                   help="evaluation, compare (or any other suspensionlab) JSON files")
    add_out(p, "the HTML file to write", required=True, metavar="FILE.html")
    p.add_argument("--title", default=None, help="page title (default from the inputs)")


def run(args: argparse.Namespace) -> int:
    import shlex

    from ..evaluation.html_report import write_report

    command = " ".join(shlex.quote(a) for a in ["suspensionlab", "report", *args.results,
                                                "--out", args.out,
                                                *(["--title", args.title] if args.title else [])])
    path = write_report(args.results, args.out, title=args.title, command=command)
    print_written([(path, f"{path.stat().st_size / 1024:.0f} KiB, self-contained")])
    return 0


COMMANDS = {"report": ("write one self-contained HTML report from evaluation/compare JSON",
                       add_arguments, run)}
