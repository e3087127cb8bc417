"""The one entry point, ``suspensionlab COMMAND``: the commands of `COMMAND_MODULES`.

Each command module exposes ``COMMANDS = {name: (help, add_arguments, run)}`` and imports
nothing heavy at module level nor while adding its arguments (the constants its help
shows come from light modules: `evaluation.defaults`, `controllers.names`); `run`
imports what the command uses. So ``suspensionlab --help`` and every
``suspensionlab COMMAND --help`` import none of numba, scipy, torch, gymnasium and
matplotlib (tests/test_start.py). Bad input prints one line and exits 2, without a
traceback. Ctrl-C (SIGINT) and SIGTERM print one line, what the command kept and how to
continue it (`common.interrupts`: each command says so with ``when_interrupted``), and exit
130 or 143, without a traceback.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import sys

from ._version import __version__
from .common import interrupts
from .common.validation import InputError

COMMAND_MODULES = (
    "suspensionlab.commands.simulate",
    "suspensionlab.commands.evaluate",
    "suspensionlab.commands.train",
    "suspensionlab.commands.compare",
    "suspensionlab.commands.frontier",
    "suspensionlab.commands.export",
    "suspensionlab.commands.report",
    "suspensionlab.commands.sweep",
)


class Parser(argparse.ArgumentParser):
    """argparse's parser, whose error on a bad value is one line, as every other refusal
    is (no usage block before it): ``suspensionlab simulate: error: argument --k: invalid
    int value: 'x' (--help lists the options)``, exit 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (--help lists the "
                     "options)\n")


def build_parser(command: str | None = None, everything: bool = True
                 ) -> tuple[argparse.ArgumentParser, dict]:
    """The parser and {command: run}.

    With ``everything=False`` only the chosen `command`'s arguments are added (a command's
    heavy imports happen in its ``add_arguments``), so that ``suspensionlab --help`` and
    each command's run load only what they use.
    """
    commands = {}
    for module_name in COMMAND_MODULES:
        commands.update(importlib.import_module(module_name).COMMANDS)
    parser = Parser(prog="suspensionlab", description=describe(commands))
    parser.add_argument("--version", action="version", version=f"suspensionlab {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    runners = {}
    for name, (help_text, add_arguments, run) in commands.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if everything or name == command:
            add_arguments(p)
        runners[name] = run
    return parser, runners


def describe(commands: dict) -> str:
    """The top-level ``--help`` description, built from the commands themselves."""
    return (f"suspensionlab {__version__}, vehicle active-suspension control research: "
            f"{len(commands)} commands ({', '.join(commands)}); "
            "`suspensionlab COMMAND --help` shows the options of one.")


def _one_line(exc: BaseException) -> str:
    """The first line of an error's message; for OS errors the file and the reason."""
    if isinstance(exc, OSError) and exc.strerror:
        where = f"{exc.filename}: " if exc.filename else ""
        also = f" -> {exc.filename2}" if getattr(exc, "filename2", None) else ""
        return f"{where}{exc.strerror}{also}"
    text = str(exc)
    return text.splitlines()[0] if text.strip() else type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    """Run one command line (`argv`, else the process's own); the exit status: 0, 2 for bad
    input, 130 when interrupted by Ctrl-C (SIGINT), 143 by SIGTERM.

    Called without `argv` this is the program (the ``suspensionlab`` script, ``python -m
    suspensionlab``), which ends when it returns: it then freezes the garbage collector's
    objects (`gc.freeze`), so that the interpreter's collections at exit skip numba's typing
    tables and compiled objects and the system frees the memory (BENCHMARKS.md: the exit's
    cost). The commands close what they write (atomic writes), and atexit handlers still
    run. A caller that passes `argv` (a test, a notebook) keeps its collector as it was.
    """
    restore = interrupts.install()
    if argv is not None:
        try:
            return _run(list(argv))
        finally:
            restore()
    # The program keeps the handlers: after an interrupt they are the system's defaults,
    # so that a second Ctrl-C while the interpreter exits (atexit: Ray's shutdown) ends it.
    status = _run(sys.argv[1:])
    gc.freeze()
    return status


def _run(argv: list[str]) -> int:
    chosen = next((a for a in argv if not a.startswith("-")), None)
    try:
        return _dispatch(argv, chosen)
    except KeyboardInterrupt as exc:         # Ctrl-C, or SIGTERM (interrupts.Terminated)
        return _interrupted(chosen or "", exc)
    except Exception:
        if interrupts.received() is None:
            raise
        # A library made its own error of the interrupt (numba, interrupted while it
        # compiles, raises RuntimeError): it is the interrupt still.
        return _interrupted(chosen or "", KeyboardInterrupt())


def _dispatch(argv: list[str], chosen: str | None) -> int:
    parser, runners = build_parser(chosen, everything=False)
    try:
        args, extra = parser.parse_known_args(argv)
    except SystemExit as exc:            # --help, --version, or a bad value (one line)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    if extra:                            # named by the command, not by the top parser
        print(f"suspensionlab {args.command}: error: unrecognized arguments: "
              f"{' '.join(extra)} (--help lists the options)", file=sys.stderr)
        return 2
    try:
        return int(runners[args.command](args) or 0)
    except BrokenPipeError:          # output piped into `head` and closed early
        return 0
    except (InputError, OSError) as exc:
        if interrupts.received() is not None:
            raise KeyboardInterrupt from exc       # made of the interrupt: see `_run`
        # Bad input and what the file system refused (missing, not a folder, full disk...);
        # anything else is a bug and keeps its traceback.
        print(f"suspensionlab {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2


def _interrupted(command: str, exc: KeyboardInterrupt) -> int:
    """The one line of an interrupt (what was kept, how to continue) and its exit status."""
    interrupts.handled()
    how = "terminated" if interrupts.terminated(exc) else "interrupted"
    try:
        sys.stdout.flush()
    except OSError:                  # a closed pipe: the line on stderr still counts
        pass
    print(f"suspensionlab {command}: {how} ({interrupts.signal_name(exc)}); "
          f"{interrupts.describe()}", file=sys.stderr, flush=True)
    return interrupts.exit_code(exc)


if __name__ == "__main__":
    sys.exit(main())
