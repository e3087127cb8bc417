"""Shared fixtures: the repository root and the optional reference files in ../shared."""

from __future__ import annotations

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


@pytest.fixture
def authors_actor_path() -> Path:
    """The authors' published actor (a state_dict); tests using it skip when it is absent."""
    if not AUTHORS_ACTOR.is_file():
        pytest.skip(f"authors' actor not found at {AUTHORS_ACTOR}")
    return AUTHORS_ACTOR
