"""Numba's on-disk cache for kernels built in closures (the car kernels of `vehicle.car`).

Numba keys a cached closure by a hash of its pickled closure cells. A compiled function in a
cell pickles with its dispatcher's uuid, which numba draws at random per process, so a
closure that calls other compiled closures (the car's step kernel calls its RK4, which calls
the car's equations) never matched its cache entry: every process compiled the car
kernels again (26 CPU-s for the full car's step kernel, about a minute of wall time at
load 8, before the first step of every ``compare``/``evaluate``/``train`` run).
`stable_uuids` gives such dispatchers a uuid derived from what they are (their bytecode,
qualified name and closure contents, recursively), the same in every process. Numba still
compares the whole pickled closure, so a changed kernel is never mistaken for a cached one.
"""

from __future__ import annotations

import hashlib

from numba.core.dispatcher import Dispatcher


def stable_uuids(*dispatchers):
    """Give `dispatchers` and every dispatcher their closures and globals reach a content
    uuid (unless one was drawn already); returns `dispatchers` as a tuple."""
    seen: dict[int, str] = {}

    def visit(d: Dispatcher) -> str:
        if id(d) in seen:
            return seen[id(d)]
        f = d.py_func
        parts = []
        for cell in f.__closure__ or ():
            v = cell.cell_contents
            parts.append(visit(v) if isinstance(v, Dispatcher) else repr(v))
        for name in f.__code__.co_names:
            v = f.__globals__.get(name)
            if isinstance(v, Dispatcher):
                parts.append(visit(v))
        digest = hashlib.sha256(f.__code__.co_code + f.__qualname__.encode()
                                + repr(parts).encode()).hexdigest()
        if getattr(d, "_MemoMixin__uuid", None) is None:
            d._set_uuid(f"suspensionlab-{digest[:32]}")
        seen[id(d)] = d._uuid
        return seen[id(d)]

    for d in dispatchers:
        if isinstance(d, Dispatcher):
            visit(d)
    return dispatchers
