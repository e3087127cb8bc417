"""The car kernels' dispatchers get the same uuid in every process (so numba's on-disk cache
of the closures is found again, `vehicle.jit_cache`), and different kernels different ones;
inputs of any layout reach a kernel as one type (one compilation)."""

import subprocess
import sys

import numpy as np
from numba.core.dispatcher import Dispatcher

from suspensionlab.vehicle import PAPER, car, quarter_car
from suspensionlab.vehicle.jit_cache import kernel_array, read_only, stable_uuids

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


def test_kernel_array_is_one_type_and_copies_only_when_it_must():
    a = np.arange(6.0)
    assert kernel_array(a) is a                               # already the kernels' type
    views = [np.arange(12.0)[::2], np.broadcast_to(a, (6,)), np.asfortranarray(
        np.ones((6, 2)))[:, 1], np.arange(6, dtype=np.float32), 2.5]
    for v in views:
        k = kernel_array(v, (6,))
        assert k.flags.c_contiguous and k.flags.writeable and k.dtype == np.float64
        np.testing.assert_array_equal(k, np.broadcast_to(np.asarray(v, np.float64), (6,)))
    ro = np.arange(3.0)
    ro.setflags(write=False)
    assert kernel_array(ro) is not ro and not np.shares_memory(kernel_array(ro), ro)


def test_inputs_of_any_layout_run_the_one_compiled_kernel():
    """A setting's strided column, a read-only (broadcast) array, an F-ordered road: the
    quarter car's step kernel has no new signature after the first call."""
    n, kernel = 4, quarter_car._serial_blocked
    state = np.zeros((n, 4))
    step = quarter_car.step
    ref = step(state, np.full(n, 100.0), np.full(n, 50.0), np.full((n, 2), 0.01), PAPER, 0.01)
    known = set(kernel.signatures)
    setting = np.tile([50.0, 100.0], (n, 1))                  # columns c_a, k_a: strided
    ro = np.broadcast_to(np.full(n, 100.0), (n,))
    road = np.asfortranarray(np.full((n, 2), 0.01))
    for k_a, c_a, x_r in ((setting[:, 1], setting[:, 0], road), (ro, 50.0, road[:, :2])):
        got = step(state, k_a, c_a, x_r, PAPER, 0.01)
        np.testing.assert_array_equal(got[0], ref[0])
        np.testing.assert_array_equal(got[1], ref[1])
    assert set(kernel.signatures) == known


def test_a_writable_parameter_table_runs_the_frozen_tables_kernel():
    """The envs' spread writes its own parameter rows; `rows` freezes its: one kernel type."""
    n, kernel = 3, quarter_car._serial_kernel
    frozen = quarter_car.rows([PAPER] * n)
    assert read_only(frozen.p) is frozen.p
    mine = quarter_car.Rows(frozen.p.copy(), frozen.nl.copy())
    assert mine.p.flags.writeable and not read_only(mine.p).flags.writeable
    args = (np.zeros((n, 4)), 100.0, 50.0, np.full((n, 2), 0.01))
    ref = quarter_car.step(*args, frozen, 0.01)
    known = set(kernel.signatures)
    got = quarter_car.step(*args, mine, 0.01)
    np.testing.assert_array_equal(got[0], ref[0])
    assert set(kernel.signatures) == known and mine.p.flags.writeable
