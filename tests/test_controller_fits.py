"""A controller that does not fit the vehicle is refused in one line before the first
simulation, in Python and on the command line; the Python API takes the CLI's vehicle names."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from suspensionlab.cli import main
from suspensionlab.common.validation import InputError
from suspensionlab.controllers import Passive, Skyhook, make_controller
from suspensionlab.controllers.policy import load_policy
from suspensionlab.controllers.sb3 import SB3Policy
from suspensionlab.evaluation import compare as compare_module
from suspensionlab.evaluation import runner
from suspensionlab.roads import paper_iso_road
from suspensionlab.rollout.protocols import check_fits
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle.registry import make_vehicle, resolve_vehicle

VEHICLES = ("quarter", "half", "full")
simulate_module = importlib.import_module("suspensionlab.rollout.simulate")


@pytest.fixture
def no_work(monkeypatch):
    """Any simulation started fails the test: the refusal must come first."""
    def forbidden(*args, **kwargs):
        raise AssertionError("a simulation started before the controller was checked")

    monkeypatch.setattr(simulate_module, "Rollout", forbidden)
    monkeypatch.setattr(runner, "run_scenario", forbidden, raising=False)
    monkeypatch.setattr(runner, "baseline", forbidden)


def test_a_quarter_car_policy_on_a_car_is_refused_before_work(no_work):
    road = paper_iso_road("E", np.random.default_rng(0))
    policy = load_policy("pretrained")
    with pytest.raises(InputError, match="made for the quarter car, not the half car"):
        simulate("half", road, policy)
    with pytest.raises(InputError, match="made for the quarter car, not the full car"):
        runner.evaluate(policy, "standard", k=1, vehicle="full")


def test_compare_checks_every_controller_before_the_baseline(monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("the passive baseline ran before the controllers were checked")

    monkeypatch.setattr(runner, "baseline", forbidden)
    with pytest.raises(InputError, match="'pretrained' is made for the quarter car"):
        compare_module.compare(["passive", "pretrained"], "standard", k=1, vehicle="half")


def test_a_law_with_the_wrong_action_size_is_refused():
    """Skyhook on its own is a quarter-car law: two actions, where the half car takes
    four (make_controller runs it per corner instead)."""
    with pytest.raises(InputError, match=r"gives actions of shape \(3, 2\).*takes 4"):
        check_fits(Skyhook(), make_vehicle("half"), 3)
    check_fits(make_controller("skyhook", vehicle="half"), make_vehicle("half"), 3)


def test_an_observation_the_vehicle_cannot_give_is_refused():
    class Odd(Passive):
        observation = "no-such-set"

    with pytest.raises(InputError, match="observation 'no-such-set'"):
        check_fits(Odd(4), make_vehicle("half"))


@pytest.mark.parametrize("vehicle", VEHICLES)
@pytest.mark.parametrize("name", ["passive", "skyhook", "groundhook", "lqr", "add"])
def test_the_registry_builds_controllers_that_fit(vehicle, name):
    check_fits(make_controller(name, vehicle=vehicle), make_vehicle(vehicle), 2)


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_the_python_api_takes_vehicle_names(vehicle):
    assert resolve_vehicle(vehicle).name == vehicle
    model = make_vehicle(vehicle)
    assert resolve_vehicle(model) is model and resolve_vehicle(None).name == "quarter"
    road = paper_iso_road("C", np.random.default_rng(0))
    by_name = simulate(vehicle, road, Passive(model.n_actuators), steps=20)
    by_model = simulate(model, road, Passive(model.n_actuators), steps=20)
    np.testing.assert_array_equal(by_name.v_b, by_model.v_b)


class _Model:
    """An SB3-like model: a fixed action of its action space's size."""

    def __init__(self, n: int) -> None:
        self.action_space = type("Box", (), {"shape": (n,)})()

    def predict(self, obs, deterministic=True):
        return np.full((obs.shape[0], self.action_space.shape[0]), 0.5, np.float32), None


def test_sb3_policy_sizes_itself_from_the_model():
    half = make_vehicle("half")
    check_fits(SB3Policy(_Model(4)), half, 3)
    road = paper_iso_road("E", np.random.default_rng(0))
    rec = simulate(half, road, SB3Policy(_Model(4)), steps=10)
    assert rec.v_b.shape == (1, 10)
    with pytest.raises(InputError, match="does not fit the half car"):
        check_fits(SB3Policy(_Model(2)), half, 3)


@pytest.mark.parametrize("argv", [
    ["evaluate", "--vehicle", "half", "--controller", "pretrained", "--k", "1"],
    ["simulate", "--vehicle", "half", "--controller", "pretrained", "--duration", "1"],
    ["compare", "--vehicle", "half", "--controllers", "passive,pretrained", "--k", "1"],
    ["simulate", "--vehicle", "full", "--controller", "pretrained-preview", "--duration", "1"],
])
def test_the_cli_refuses_in_one_line(argv, capsys, no_work):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "made for the quarter car" in err[0], err


def test_a_quarter_car_policy_runs_per_corner_only_when_asked():
    """``per-corner:pretrained`` drives each corner of the car with the quarter-car policy,
    on that corner's block of the per-corner observation."""
    from suspensionlab.rollout.observations import layout

    half = make_vehicle("half")
    ctrl = make_controller("per-corner:pretrained", vehicle="half")
    check_fits(ctrl, half, 3)
    policy = load_policy("pretrained")
    obs = np.random.default_rng(0).normal(0.0, 0.3, (3, 12))
    ctrl.reset(3)
    got = ctrl.act(obs)
    blocks = [b for b in layout("paper", half.n_states, half.n_corners).values()]
    for c in range(half.n_corners):
        cols = np.concatenate([np.arange(b.start, b.stop)[c::half.n_corners] for b in blocks])
        np.testing.assert_array_equal(got[:, 2 * c:2 * c + 2], policy.act(obs[:, cols]))
    with pytest.raises(InputError, match="quarter-car policy after 'per-corner:'"):
        make_controller("per-corner:skyhook", vehicle="half")
    with pytest.raises(InputError, match="half or full car"):
        make_controller("per-corner:pretrained", vehicle="quarter")


def test_compare_refuses_an_oracle_row_before_the_baseline(monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("the passive baseline ran before the rows were checked")

    monkeypatch.setattr(runner, "baseline", forbidden)
    with pytest.raises(InputError, match="road-aware optimum is the quarter and half car"):
        compare_module.compare(["passive", "oracle:velocity"], "standard", k=1, vehicle="full")
    with pytest.raises(InputError, match="objective"):
        compare_module.compare(["passive", "oracle:no-such"], "standard", k=1, vehicle="half")
