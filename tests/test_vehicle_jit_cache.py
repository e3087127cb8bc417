"""The car kernels' dispatchers get the same uuid in every process (so numba's on-disk cache
of the closures is found again, `vehicle.jit_cache`), and different kernels different ones."""

import subprocess
import sys

from numba.core.dispatcher import Dispatcher

from suspensionlab.vehicle import car
from suspensionlab.vehicle.jit_cache import stable_uuids

PROBE = ("from suspensionlab.vehicle import car; "
         "print(' '.join(k._uuid for k in car._kernels(4, 3, False)))")


def _cells(d: Dispatcher) -> list[Dispatcher]:
    return [c.cell_contents for c in d.py_func.__closure__ or ()
            if isinstance(c.cell_contents, Dispatcher)]


def test_uuids_are_the_same_in_every_process():
    runs = [subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                           check=True).stdout.split() for _ in range(2)]
    assert runs[0] == runs[1] and len(set(runs[0])) == 3
    assert all(u.startswith("suspensionlab-") for u in runs[0])


def test_uuids_reach_the_callees_and_differ_by_shape():
    full = car._kernels(4, 3, False)
    half = car._kernels(2, 2, False)
    rk4 = [d for d in _cells(full[0]) if d.py_func.__name__ == "rk4"][0]
    inner = _cells(rk4)
    assert inner and all(d._uuid.startswith("suspensionlab-") for d in inner)
    assert {k._uuid for k in full}.isdisjoint(k._uuid for k in half)
    assert stable_uuids(full[0]) == (full[0],)          # idempotent: the uuid stays
