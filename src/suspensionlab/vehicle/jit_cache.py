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

Numba also compiles a kernel once per argument type, and an array's type holds its layout
('C', 'F' or 'A': a strided view) and whether it is read-only (`np.broadcast_to` views,
frozen parameter tables). The callers' arrays came in every mix (a setting's column is a
strided view unless n = 1, a broadcast (n,) array read-only, a car's road F-ordered), and
each mix compiled the kernel again: 12–30 CPU-s for a quarter car's step kernel, as much
for a car's. `kernel_array` gives every input the one type: C-contiguous, writable;
`read_only` the parameter tables theirs (read-only: `rows` freezes its tables, the envs'
parameter spread writes its own).
"""

from __future__ import annotations

import hashlib

import numpy as np
from numba.core.dispatcher import Dispatcher


def kernel_array(a, shape: tuple[int, ...] | None = None, dtype=np.float64) -> np.ndarray:
    """`a` as a kernel's input: C-contiguous, writable, of `dtype` (broadcast to `shape` if
    given); `a` itself when it is one already, else a copy (the kernels never write their
    inputs). One type per input, so each kernel compiles once (module docstring)."""
    a = np.asarray(a, dtype=dtype)
    if shape is not None and a.shape != shape:
        a = np.broadcast_to(a, shape)
    if not (a.flags.c_contiguous and a.flags.writeable and a.flags.aligned):
        a = np.array(a, dtype=dtype, order="C")
    return a


def read_only(a: np.ndarray) -> np.ndarray:
    """`a`, or a read-only view of it if it is writable (a parameter table's one type)."""
    if not a.flags.writeable:
        return a
    v = a.view()
    v.flags.writeable = False
    return v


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
