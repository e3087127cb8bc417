"""Start-up and `reproduce` times: ``import suspensionlab``, ``suspensionlab --help``, every
``suspensionlab COMMAND --help`` and ``suspensionlab reproduce``, each in a fresh process.

    .venv/bin/python benchmarks/bench_start.py [--base /other/tree/.venv/bin/python]
        [--runs 7] [--reproduce-runs 3] [--no-reproduce]

Each start-up row is the median wall time of ``--runs`` processes (and their median CPU
time, user + system, which a shared machine's load inflates less); ``reproduce --out TMP``
is run once untimed (numba's cache and the page cache warm) and then timed
``--reproduce-runs`` times, best kept. This tree's commands run with its ``src`` first on
``PYTHONPATH`` (whichever interpreter runs the script); with ``--base`` (the interpreter of
another installed tree, e.g. the main branch's venv, run without ``PYTHONPATH`` so that it
imports its own install) the two take turns measurement by measurement, so that both see
the same load, and the table has a column for each; the header names the package folder
each imports. The commands run through the ``suspensionlab`` script beside each interpreter
(what a user types), else ``python -m suspensionlab``. The load average before and after is
printed: note it beside any number.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "src"))

from suspensionlab.cli import build_parser  # noqa: E402  (the command list of this tree)

TARGET = 0.5
"""The start-up target of each row [s]."""
VERSIONS = ("numpy", "numba", "torch", "gymnasium", "matplotlib")
"""Packages whose versions the report names."""


def _command(python: str) -> list[str]:
    """How to run ``suspensionlab`` with `python`'s installation."""
    script = Path(python).parent / "suspensionlab"
    return [str(script)] if script.is_file() else [python, "-m", "suspensionlab"]


def _env(label: str) -> dict[str, str]:
    """The environment of tree `label`'s processes: this tree's src first on PYTHONPATH, the
    base tree with no PYTHONPATH (its interpreter's own install)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    if label == "this tree":
        env["PYTHONPATH"] = str(REPO / "src")
    return env


def _timed(argv: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall [s], CPU user + system [s]) of one run of `argv`, its output discarded."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True,
                   env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _cases(python: str) -> dict[str, list[str]]:
    """Row label → the argv of that row for `python`'s tree."""
    cli = _command(python)
    _, runners = build_parser(None, everything=False)
    cases = {"import suspensionlab": [python, "-c", "import suspensionlab"],
             "suspensionlab --help": [*cli, "--help"]}
    for name in runners:
        cases[f"suspensionlab {name} --help"] = [*cli, name, "--help"]
    return cases


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def _versions(python: str, env: dict[str, str]) -> str:
    """The package folder that `python` imports under `env`, and the `VERSIONS`."""
    code = ("import importlib.metadata as m, importlib.util as u; "
            "print(u.find_spec('suspensionlab').submodule_search_locations[0] + ': ' + "
            f"', '.join(f'{{p}} ' + m.version(p) for p in {VERSIONS!r}))")
    return subprocess.run([python, "-c", code], capture_output=True, text=True, check=True,
                          env=env).stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default=None,
                    help="python of another installed tree, measured in turn (e.g. main's)")
    ap.add_argument("--runs", type=int, default=7, help="processes per start-up row (median)")
    ap.add_argument("--reproduce-runs", type=int, default=3,
                    help="timed reproduce runs per tree after one warm-up (best)")
    ap.add_argument("--no-reproduce", action="store_true", help="start-up rows only")
    args = ap.parse_args()
    trees = {"this tree": sys.executable}
    if args.base:
        trees = {"base": args.base, **trees}
    for label, py in trees.items():
        print(f"{label}: {py}, {_versions(py, _env(label))}")
    print(f"load average before: {_load()} (1, 5, 15 min) on {os.cpu_count()} cores")

    cases = {label: _cases(py) for label, py in trees.items()}
    rows = list(cases["this tree"])
    wall: dict[tuple[str, str], list[float]] = {}
    cpu: dict[tuple[str, str], list[float]] = {}
    for _ in range(args.runs):
        for row in rows:
            for label in trees:
                argv = cases[label].get(row)
                if argv is None:
                    continue
                w, c = _timed(argv, _env(label))
                wall.setdefault((label, row), []).append(w)
                cpu.setdefault((label, row), []).append(c)

    results = {}
    if not args.no_reproduce:
        row = "suspensionlab reproduce (warm, best)"
        rows.append(row)
        with tempfile.TemporaryDirectory() as tmp:
            outs = {label: str(Path(tmp) / f"out{i}") for i, label in enumerate(trees)}
            for label, py in trees.items():          # warm-up: numba's cache, page cache
                _timed([*_command(py), "reproduce", "--out", outs[label]], _env(label))
            for _ in range(args.reproduce_runs):
                for label, py in trees.items():
                    shutil.rmtree(outs[label], ignore_errors=True)
                    w, c = _timed([*_command(py), "reproduce", "--out", outs[label]],
                                  _env(label))
                    results.setdefault(label, []).append((w, c))
        for label, runs in results.items():
            best = min(runs)
            wall[(label, row)], cpu[(label, row)] = [best[0]], [best[1]]

    width = max(len(r) for r in rows) + 2
    head = "".join(f"{label + ' wall':>16}{'CPU':>8}" for label in trees)
    print(f"\n{'':<{width}}{head}" + (f"{'ratio':>8}" if args.base else ""))
    for row in rows:
        line = f"{row:<{width}}"
        for label in trees:
            if (label, row) in wall:
                line += (f"{statistics.median(wall[(label, row)]):>15.2f}s"
                         f"{statistics.median(cpu[(label, row)]):>7.2f}s")
            else:
                line += f"{'—':>16}{'':>8}"
        if args.base and ("base", row) in wall:
            ratio = (statistics.median(wall[("this tree", row)])
                     / statistics.median(wall[("base", row)]))
            line += f"{ratio:>8.2f}"
        print(line)
    slow = [r for r in rows if "reproduce (" not in r
            and statistics.median(wall[("this tree", r)]) > TARGET]
    print(f"\nload average after: {_load()}")
    print(f"start-up rows over {TARGET} s (this tree): {', '.join(slow) if slow else 'none'}")


if __name__ == "__main__":
    main()
