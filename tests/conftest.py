"""Shared fixtures: the repository root and the optional reference files in ../shared."""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import pytest

import suspensionlab
from suspensionlab.controllers.policy import authors_actor_path

REPO = Path(__file__).resolve().parent.parent
AUTHORS_ACTOR = authors_actor_path()

if not Path(suspensionlab.__file__).resolve().is_relative_to(REPO / "src"):
    raise pytest.UsageError(f"suspensionlab is imported from {suspensionlab.__file__}, not from "
                            f"this checkout's src/ ({REPO / 'src'}): the tests would test "
                            "another tree")


# Under pytest-xdist (`make test`, --dist loadgroup) tests that share an expensive start run on
# one worker: every test that compiles a half- or full-car kernel ("car": numba compiles each
# car kernel once there, 15-30 CPU-s each, and caches it, where two workers used to compile
# the same kernels side by side), and a module whose module-scoped fixture runs the real
# commands ("report": once, not once per worker).
GROUPS = {
    "car": ("test_actuation_cars.py", "test_car_plant.py", "test_cli_vehicles.py",
            "test_rollout_differentiable.py", "test_apg_cars.py",
            "test_controllers_car_lqr.py", "test_controllers_modal_skyhook.py",
            "test_controllers_per_corner.py", "test_evaluation_seat_comfort.py",
            "test_oracle_cars.py", "test_preview_sensing.py", "test_roads_two_track.py",
            "test_train_cars_comfort.py", "test_vehicle_half_full_car.py",
            "test_agents_ddpg_train.py::test_the_trainer_trains_on_the_half_and_full_car",
            "test_robustness.py::test_the_grid_on_a_half_car",
            "test_vehicle_spread.py::test_a_half_car_env"),
    "report": ("test_report_html.py",),
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.get_closest_marker("xdist_group"):
            continue
        name = item.nodeid.rsplit("/", 1)[-1]
        for group, prefixes in GROUPS.items():
            if name.startswith(prefixes):
                item.add_marker(pytest.mark.xdist_group(group))
                break


def _compile_once_across_workers() -> None:
    """Under pytest-xdist, one worker at a time compiles a cached kernel (a file lock per
    kernel): a worker that needs a kernel another is compiling waits for it, then loads it
    from numba's on-disk cache instead of compiling it too (both workers start on the same
    quarter-car kernels, 10-15 CPU-s each). Results are unchanged; only who compiles."""
    import fcntl

    from numba.core import sigutils
    from numba.core.caching import NullCache
    from numba.core.dispatcher import Dispatcher

    locks = Path(tempfile.gettempdir()) / ("suspensionlab-jit-" + hashlib.sha256(
        str(REPO).encode()).hexdigest()[:12])
    held: set[str] = set()
    compile_ = Dispatcher.compile

    def compile(self, sig):
        args, _ = sigutils.normalize_signature(sig)
        if isinstance(self._cache, NullCache) or tuple(args) in self.overloads:
            return compile_(self, sig)
        f = self.py_func
        cells = [repr(c.cell_contents) for c in f.__closure__ or ()
                 if isinstance(c.cell_contents, bool | int | float | str)]
        key = hashlib.sha256(repr((f.__module__, f.__qualname__, f.__code__.co_firstlineno,
                                   cells)).encode()).hexdigest()[:24]
        if key in held:                              # this process holds it (recursion)
            return compile_(self, sig)
        locks.mkdir(exist_ok=True)
        with open(locks / key, "w") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)           # released when fh closes
            held.add(key)
            try:
                return compile_(self, sig)
            finally:
                held.discard(key)

    Dispatcher.compile = compile


if os.environ.get("PYTEST_XDIST_WORKER"):
    _compile_once_across_workers()


@pytest.fixture
def authors_actor_path() -> Path:
    """The authors' published actor (a state_dict); tests using it skip when it is absent."""
    if not AUTHORS_ACTOR.is_file():
        pytest.skip(f"authors' actor not found at {AUTHORS_ACTOR}")
    return AUTHORS_ACTOR
