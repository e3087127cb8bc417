"""Interrupts: Ctrl-C (SIGINT) and SIGTERM stop every command the same way.

`install` makes both signals raise an exception where the program is: SIGINT
`KeyboardInterrupt` (as Python does), SIGTERM `Terminated` (a `KeyboardInterrupt`
too). So the same ``finally`` blocks and ``except BaseException`` clean-ups run for
either: an atomic write removes its temp file, a run lock is released, a progress bar
is closed. No file is left half written (`common.files.atomic_write_bytes`).

An exception raised while Python runs a ``__del__`` or a garbage-collector callback is
dropped there ("Exception ignored in ..."; numba's compiler frees LLVM objects that way),
which would lose the interrupt: `install` also hooks `sys.unraisablehook`, which takes such
an interrupt and raises it again in the main thread a moment later (`_thread.interrupt_main`
from a timer thread; dropped again, it is raised again), without the traceback.

The entry point (`suspensionlab.cli`) catches the exception and prints one line, with
what the running command kept and how to continue it (`when_interrupted`, set by the
command), and exits `exit_code` (128 + the signal's number: 130 for SIGINT, 143 for
SIGTERM). From then on (`handled`) both signals have the system's default action, so that
a second one while the process exits (atexit: Ray's shutdown) ends it at once.
"""

from __future__ import annotations

import _thread
import signal
import sys
import threading
from collections.abc import Callable

__all__ = ["Terminated", "describe", "exit_code", "handled", "install", "received",
           "reclaim_sigterm", "signal_name", "terminated", "when_interrupted"]

NOTHING_KEPT = "nothing kept (its files are written whole, at the end); run it again"
"""What an interrupt keeps when the command said nothing else (`when_interrupted`)."""


REPEAT_S = 0.01
"""Delay before a dropped interrupt is raised again [s] (`_unraisable`)."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised as Ctrl-C's `KeyboardInterrupt` is (so it takes the same clean-up)."""


def _interrupted(signum: int, frame) -> None:
    global _received
    _received = signum
    if signum == signal.SIGTERM:
        raise Terminated()
    raise KeyboardInterrupt()


def _unraisable(info) -> None:
    """`sys.unraisablehook` while installed: an interrupt that a ``__del__`` or a callback
    dropped is raised again in the main thread; anything else goes to the previous hook."""
    if isinstance(info.exc_value, KeyboardInterrupt) and _received is not None:
        # From another thread, a moment later: raised from here (Python code in the main
        # thread) it would be dropped again, in the hook itself.
        again = threading.Timer(REPEAT_S, _thread.interrupt_main, (_received,))
        again.daemon = True
        again.start()
        return
    _previous_hook(info)


def handled() -> None:
    """The interrupt has reached the entry point: from now on SIGINT and SIGTERM have the
    system's default action (a second one ends the process at once). Main thread only."""
    if threading.current_thread() is threading.main_thread():
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_DFL)


_installed = False
_previous_hook = sys.unraisablehook
_describe: Callable[[], str] | None = None
_received: int | None = None
"""The signal `_interrupted` took, for a library that turns the exception into another
(Ray's blocking calls raise a plain KeyboardInterrupt for any signal's exception)."""


def install() -> Callable[[], None]:
    """Route SIGINT and SIGTERM to the exceptions above; return a function that puts the
    previous handlers back.

    A signal that the process was told to ignore (a ``nohup`` or a shell's background
    job) or that has someone else's handler stays as it is; outside the main thread
    nothing is changed (Python takes signals there only).
    """
    global _installed, _previous_hook
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    ours = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL}
    for s, handler in previous.items():
        if handler is ours[s]:
            signal.signal(s, _interrupted)
    hook = sys.unraisablehook
    if hook is not _unraisable:
        _previous_hook, sys.unraisablehook = hook, _unraisable
    _installed = True

    def restore() -> None:
        global _installed, _describe, _received
        for s, handler in previous.items():
            if handler is not None:
                signal.signal(s, handler)
        if sys.unraisablehook is _unraisable:
            sys.unraisablehook = hook
        _installed, _describe, _received = False, None, None

    return restore


def reclaim_sigterm() -> None:
    """Take SIGTERM back after a library replaced its handler (``ray.init`` makes it a
    ``sys.exit``), when `install` is in effect and in the main thread."""
    if _installed and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _interrupted)


def when_interrupted(describe: Callable[[], str]) -> None:
    """Say what an interrupt of the running command keeps and how to continue it.

    `describe` is called once, after the interrupt, so it may look at what is on disk
    then (e.g. "kept 3 of 8 finished trials in sweeps/x; resume with: suspensionlab
    sweep --resume sweeps/x"). A later call replaces an earlier one; `install`'s
    restore forgets it.
    """
    global _describe
    _describe = describe


def describe() -> str:
    """What the interrupted command kept and how to continue (`when_interrupted`), or
    `NOTHING_KEPT`. A describer that fails is not allowed to hide the interrupt."""
    if _describe is None:
        return NOTHING_KEPT
    try:
        return _describe()
    except Exception:               # noqa: BLE001 - the one line must still be printed
        return "what was kept could not be listed; run the command again"


def received() -> int | None:
    """The signal taken since `install` (None: none): after it, an exception a library made
    of the interrupt (numba's cache writer raises RuntimeError when one lands while it
    compiles) is the interrupt still (`suspensionlab.cli`)."""
    return _received


def _signum(exc: BaseException) -> int:
    if isinstance(exc, Terminated) or _received == signal.SIGTERM:
        return int(signal.SIGTERM)
    return int(signal.SIGINT)


def terminated(exc: BaseException) -> bool:
    """True if `exc` came from SIGTERM (`Terminated`, or the signal taken), else Ctrl-C."""
    return _signum(exc) == signal.SIGTERM


def signal_name(exc: BaseException) -> str:
    """SIGTERM for `Terminated` (or SIGTERM taken), else SIGINT."""
    return signal.Signals(_signum(exc)).name


def exit_code(exc: BaseException) -> int:
    """128 + the signal's number: 143 for SIGTERM, 130 for SIGINT."""
    return 128 + _signum(exc)
