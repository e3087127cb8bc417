"""The command line's one vocabulary: the options every command shares, declared once, and
the list of files a command wrote, printed the same way at the end of each.

Each shared idea has one name (`SHARED`), added by one function here, so that every command
that has the idea spells it, types it and describes it the same way; only the help text that
says what it means *for that command* is the command's. An old name stays as a hidden,
deprecated alias (`DEPRECATED`) that stores into the same field and prints one line, once
per command line: ``note: --policy is deprecated; use --controller``.
``tests/test_cli_vocabulary.py`` parses every command's parser and checks that each idea it
has is under its shared name and that no command uses another spelling of it
(`SYNONYMS`) other than as a deprecated alias.

Like every module of `commands`, this one imports nothing heavy: building a parser must stay
cheap (``tests/test_start.py``).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Iterable
from pathlib import Path

SHARED: dict[str, tuple[str, ...]] = {
    "controller": ("--controller",),
    "controllers": ("--controllers",),
    "out": ("--out",),
    "json": ("--json",),
    "figures": ("--figures",),
    "k": ("--k",),
    "seed": ("--seed",),
    "vehicle": ("--vehicle",),
    "protocol": ("--protocol",),
    "road_set": ("--road-set",),
    "progress": ("--no-progress", "--quiet"),
    "cache": ("--cache-dir", "--no-cache"),
}
"""Idea → its option names, the same in every command that has the idea."""

DEPRECATED: dict[str, str] = {
    "--policy": "--controller",
    "--plot": "--figures",
    "--figure": "--figures",
    "--oracle-cache": "--cache-dir",
    "--no-oracle-cache": "--no-cache",
}
"""Old name → the shared name it was replaced by (kept as a hidden alias)."""

SYNONYMS: dict[str, tuple[str, ...]] = {
    "controller": ("--policy", "--law", "--model", "--agent"),
    "controllers": ("--policies", "--laws", "--models"),
    "out": ("-o", "--output", "--outdir", "--out-dir", "--output-dir", "--dir", "--folder"),
    "json": ("--json-out", "--results", "--save-json"),
    "figures": ("--figure", "--plot", "--plots", "--fig", "--png", "--figure-dir"),
    "k": ("--runs", "--n-roads", "--roads", "--K", "-k", "-n"),
    "seed": ("--rng", "--random-seed", "--road-seed", "--run-seed"),
    "vehicle": ("--car", "--model-vehicle", "--plant"),
    "protocol": ("--scenarios", "--suite", "--benchmark"),
    "road_set": ("--road-seeds", "--seed-base", "--roadset", "--test-set"),
    "progress": ("--progress", "--silent", "--no-bar", "--verbose", "-q"),
    "cache": ("--oracle-cache", "--no-oracle-cache", "--cache", "--cache-folder"),
}
"""Idea → spellings no command may use except as a deprecated alias (the test's list)."""

CACHE_ENV = "SUSPENSIONLAB_CACHE_DIR"
"""The user's cache folder (`common.kernel_cache.cache_root`); the oracle's under it."""


class _DeprecatedAlias(argparse.Action):
    """A hidden old name of an option: stores as the new one does and notes it, once."""

    def __init__(self, option_strings, dest, new: str = "", store_const=None, **kwargs):
        self.new = new
        self.store_const = store_const
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        noted = parser.__dict__.setdefault("_deprecated_noted", set())
        if option_string not in noted:
            noted.add(option_string)
            print(f"note: {option_string} is deprecated; use {self.new}", file=sys.stderr)
        setattr(namespace, self.dest, self.store_const if self.nargs == 0 else values)


def add_deprecated(p: argparse.ArgumentParser, old: str, new: str) -> None:
    """Make `old` a hidden, deprecated alias of the option `new` already added to `p`."""
    target = p._option_string_actions[new]
    flag = target.nargs == 0
    p.add_argument(old, dest=target.dest, action=_DeprecatedAlias, new=new,
                   default=argparse.SUPPRESS, help=argparse.SUPPRESS,
                   nargs=0 if flag else None, store_const=target.const if flag else None,
                   type=None if flag else target.type, metavar=target.metavar)


def deprecated_aliases(p: argparse.ArgumentParser) -> dict[str, str]:
    """The deprecated aliases of parser `p`: old name → the shared name."""
    return {s: a.new for a in p._actions if isinstance(a, _DeprecatedAlias)
            for s in a.option_strings}


def _aliases(p: argparse.ArgumentParser, new: str, old: Iterable[str]) -> None:
    for name in old:
        add_deprecated(p, name, new)


# --------------------------------------------------------------------------- the ideas
def add_controller(p, help: str, default: str | None = "passive",
                   deprecated: Iterable[str] = ()) -> None:
    """``--controller NAME|PATH``: the one controller a command runs (a law, a shipped
    policy or a policy file; a learned policy is a controller like any other)."""
    p.add_argument("--controller", default=default, metavar="CONTROLLER", help=help)
    _aliases(p, "--controller", deprecated)


def add_controllers(p, help: str, default: str = "all") -> None:
    """``--controllers A,B,...``: the controllers a command runs side by side."""
    p.add_argument("--controllers", default=default, metavar="LIST", help=help)


def add_out(p, help: str, default: str | None = None, required: bool = False,
            metavar: str = "PATH") -> None:
    """``--out PATH``: the command's main output (a file or a folder, as its help says)."""
    p.add_argument("--out", default=default, required=required, metavar=metavar, help=help)


def add_json(p, help: str) -> None:
    """``--json FILE``: the command's results as JSON."""
    p.add_argument("--json", default=None, metavar="FILE", help=help)


def add_figures(p, help: str, deprecated: Iterable[str] = ()) -> None:
    """``--figures PATH``: where the command's figures go."""
    p.add_argument("--figures", default=None, metavar="PATH", help=help)
    _aliases(p, "--figures", deprecated)


def add_k(p, help: str, default: int | None = None) -> None:
    """``--k K``: roads (runs) per scenario."""
    p.add_argument("--k", type=int, default=default, metavar="K", help=help)


def add_seed(p, help: str, default: int | None = 0) -> None:
    """``--seed N``: the command's seed (what it seeds, its help says)."""
    p.add_argument("--seed", type=int, default=default, metavar="N", help=help)


def add_protocol(p, help: str, default: str = "paper") -> None:
    """``--protocol NAME``: one of `evaluation.defaults.ALL_PROTOCOLS`."""
    from ..evaluation.defaults import ALL_PROTOCOLS

    p.add_argument("--protocol", default=default, choices=ALL_PROTOCOLS, help=help)


def add_road_set(p) -> None:
    """``--road-set NAME|BASE``: the road set of the protocol's random roads
    (`roads.seeds.road_set_base`), checked when the command starts."""
    from ..roads.seeds import ROAD_SETS

    p.add_argument("--road-set", default="test", metavar="NAME|BASE",
                   help=f"the random roads: {', '.join(ROAD_SETS)} (held-out sets no "
                        "training, tuning or selection uses) or a seed base (default test, "
                        "every table's own)")


def road_set(args: argparse.Namespace) -> str:
    """``--road-set``, checked (an `InputError` naming it otherwise): the set's name or base."""
    from ..roads.seeds import road_set_base

    road_set_base(args.road_set, "--road-set")
    return str(args.road_set).strip()


def add_vehicle(p, help: str | None = None, default: str | None = "quarter",
                extra: str = "") -> None:
    """``--vehicle quarter|half|full|MAP.toml``."""
    p.add_argument("--vehicle", default=default, help=help or (
        "quarter (the seed's), half (4 DOF), full (7 DOF) or MAP.toml (a vehicle FMU and "
        "its variable map, run through FMPy); the classic laws act per corner on a car"
        + extra + " (default quarter)"))


def add_progress(p, what: str = "the progress bar") -> None:
    """``--no-progress`` / ``--quiet``: no progress on stderr. The list of the files written
    (stdout) is printed all the same."""
    p.add_argument("--no-progress", "--quiet", dest="no_progress", action="store_true",
                   help=f"no progress on stderr ({what}); results and the files written "
                        "are still printed")


def add_cache(p, what: str, deprecated: Iterable[str] = (),
              deprecated_off: Iterable[str] = ()) -> None:
    """``--cache-dir DIR`` and ``--no-cache``: the folder of a command's cache (default
    `default_cache_dir`), or none."""
    p.add_argument("--cache-dir", default=None, metavar="DIR",
                   help=f"folder of the {what} cache, shared by every run and keyed on "
                        f"everything it depends on (default ${CACHE_ENV}/oracle, else "
                        "$XDG_CACHE_HOME/suspensionlab/oracle, else "
                        "~/.cache/suspensionlab/oracle)")
    p.add_argument("--no-cache", action="store_true",
                   help=f"do not read or write the {what} cache")
    _aliases(p, "--cache-dir", deprecated)
    _aliases(p, "--no-cache", deprecated_off)


def cache_dir(args: argparse.Namespace) -> Path | None:
    """The cache folder of ``--cache-dir`` / ``--no-cache`` (None: no cache), checked: an
    `InputError` naming ``--cache-dir`` unless it is (or can be made) a writable folder."""
    from ..common.files import check_output_folder

    if args.no_cache:
        return None
    if args.cache_dir is not None:
        return check_output_folder(args.cache_dir, "--cache-dir")
    from ..agents.oracle.cache import default_cache_dir

    folder = default_cache_dir()
    return check_output_folder(folder, f"--cache-dir (default, from ${CACHE_ENV} or the "
                                       "user's cache folder)")


# --------------------------------------------------------------------------- figures
def figure_file(path: str, name: str) -> str:
    """The figure file of a ``--figures PATH`` that takes one figure: `PATH` itself, or
    `PATH`/`name` when `PATH` is a folder (an existing one, or one ending in ``/``)."""
    if path.strip() and (path.endswith(("/", os.sep)) or Path(path).is_dir()):
        return str(Path(path) / name)
    return path


# --------------------------------------------------------------------------- outputs
def written_since(folder: str | Path, since: float) -> list[Path]:
    """What a command wrote in `folder` since `since` (`time.time()`): its files modified
    since then and, for a subfolder with such files, the subfolder once; hidden entries
    (locks, journals, temp files) left out."""
    folder = Path(folder)
    out = []
    try:
        entries = sorted(folder.iterdir())
    except OSError:
        return out
    for entry in entries:
        if entry.name.startswith("."):
            continue
        try:
            if entry.is_dir():
                if _newest(entry) >= since:
                    out.append(entry)
            elif entry.is_file() and entry.stat().st_mtime >= since:
                out.append(entry)
        except OSError:
            continue
    return out


def _newest(folder: Path) -> float:
    newest = float("-inf")
    for root, dirs, files in os.walk(folder):
        dirs[:] = [d for d in dirs if not d.startswith(".")]
        for f in files:
            if not f.startswith("."):
                try:
                    newest = max(newest, os.stat(os.path.join(root, f)).st_mtime)
                except OSError:
                    pass
    return newest


def new_files(folder: str | Path, since: float) -> int:
    """How many files under `folder` were written since `since` (`time.time()`)."""
    n = 0
    for root, _, files in os.walk(folder):
        for f in files:
            try:
                n += not f.startswith(".") and os.stat(os.path.join(root, f)).st_mtime >= since
            except OSError:
                pass
    return n


def print_written(paths: Iterable[str | Path | tuple[str | Path, str]]) -> None:
    """The end of every command: one line per file written, ``wrote PATH`` (a folder as
    ``wrote DIR/``), with a note in brackets when given as (path, note). On stdout, and
    printed whatever ``--quiet`` says: quiet hides progress, never where results went."""
    for item in paths:
        path, note = item if isinstance(item, tuple) else (item, "")
        text = str(path)
        if Path(path).is_dir() and not text.endswith("/"):
            text += "/"
        print(f"wrote {text}" + (f" ({note})" if note else ""))


def print_cache(folder: Path | None, since: float, what: str = "oracle cache") -> None:
    """The line that says where a cache is and what this run added to it: ``wrote DIR/
    (oracle cache, N new files)``, or ``oracle cache: DIR/ (nothing new)``."""
    if folder is None:
        return
    n = new_files(folder, since) if folder.is_dir() else 0
    if n:
        print(f"wrote {folder}/ ({what}, {n} new file{'s' if n != 1 else ''})")
    else:
        print(f"{what}: {folder}/ (nothing new)")
