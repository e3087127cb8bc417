"""What produced a result: the command line a result file records (``"command"``)."""

from __future__ import annotations

import shlex
import sys
from collections.abc import Sequence


def command_line(command: str, argv: Sequence[str] | None = None) -> str | None:
    """The shell-quoted command line of this process when it runs ``suspensionlab COMMAND``
    (`argv`, default ``sys.argv``; the program shown as ``suspensionlab`` whether it started
    as the script or as ``python -m suspensionlab``), else None: a call from Python (a test,
    a notebook, ``cli.main([...])``) has no command line of its own to record.

    >>> command_line("evaluate", ["/venv/bin/suspensionlab", "evaluate", "--k", "2",
    ...                           "--json", "my results.json"])
    "suspensionlab evaluate --k 2 --json 'my results.json'"
    >>> command_line("evaluate", ["pytest", "tests/test_report_html.py"]) is None
    True
    """
    argv = list(sys.argv if argv is None else argv)
    if len(argv) < 2 or argv[1] != command:
        return None
    return shlex.join(["suspensionlab", *map(str, argv[1:])])
