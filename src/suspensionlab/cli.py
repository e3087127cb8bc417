"""The one entry point: `suspensionlab simulate | train | evaluate | reproduce | compare`.

Each subcommand lives in its own module that exposes ``COMMANDS = {name: (help,
add_arguments, run)}`` and imports nothing heavy (torch) at module level. Bad
input prints one line and exits 2, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__

COMMAND_MODULES = (
    "suspensionlab.commands_simulate",
    "suspensionlab.evaluation.commands",
    "suspensionlab.agents.ddpg.command",
    "suspensionlab.compare",
)


def build_parser() -> tuple[argparse.ArgumentParser, dict]:
    parser = argparse.ArgumentParser(prog="suspensionlab", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"suspensionlab {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    runners = {}
    for module_name in COMMAND_MODULES:
        for name, (help_text, add_arguments, run) in importlib.import_module(
                module_name).COMMANDS.items():
            add_arguments(sub.add_parser(name, help=help_text, description=help_text))
            runners[name] = run
    return parser, runners


def main(argv: list[str] | None = None) -> int:
    parser, runners = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(runners[args.command](args) or 0)
    except (ValueError, FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"suspensionlab {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except BrokenPipeError:          # output piped into `head` and closed early
        return 0
    except KeyboardInterrupt:
        print(f"suspensionlab {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
