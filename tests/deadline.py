"""A call that must return in time: a test that would hang fails instead."""

from __future__ import annotations

import threading

import pytest


def within(seconds: float, fn, *args):
    """fn(*args) in a daemon thread; fail (not hang) if it does not return in time."""
    out: dict = {}

    def run():
        try:
            out["value"] = fn(*args)
        except BaseException as exc:            # noqa: BLE001 - handed to the test
            out["error"] = exc

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(seconds)
    if t.is_alive():
        pytest.fail(f"{getattr(fn, '__name__', fn)} blocked for more than {seconds} s")
    if "error" in out:
        raise out["error"]
    return out["value"]
