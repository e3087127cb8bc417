"""Plant FMUs (quarter, half, full car; the seed's and the force actuator) checked in FMPy.

The reference is the project's own closed loop (`simulate`, numba kernels): the FMU, a C
transcription of the same equations driven through FMPy with that loop's road and
settings, must give every one of its outputs to `PLANT_TOLERANCE` (1e-9 relative to
max(1, |signal|)); measured: 0.0 (the same operations in the same order). A changed
parameter must move the FMU off the default model and onto the changed one.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from fmpy.fmi1 import FMICallException  # noqa: E402

from suspensionlab.cli import main  # noqa: E402
from suspensionlab.common.validation import InputError  # noqa: E402
from suspensionlab.controllers.registry import make_controller  # noqa: E402
from suspensionlab.export.c_export import find_compiler  # noqa: E402
from suspensionlab.export.fmu_check import (  # noqa: E402
    PLANT_TOLERANCE,
    PlantRun,
    native_value,
    validate,
    verify_plant,
)
from suspensionlab.export.fmu_plant import export_plant_fmu  # noqa: E402
from suspensionlab.roads.paper import paper_iso_road  # noqa: E402
from suspensionlab.rollout.simulate import simulate  # noqa: E402
from suspensionlab.vehicle.registry import VEHICLES  # noqa: E402

pytestmark = pytest.mark.skipif(find_compiler() is None,
                                reason="no C compiler (CC, cc, gcc, clang) found")
CASES = [(v, f) for v in VEHICLES for f in (None, 2000.0)]
"""(vehicle, force_max): each vehicle with the seed's actuator and the force actuator."""


@pytest.fixture(scope="module")
def plant(tmp_path_factory):
    """(vehicle, force_max) → (model, path of its plant FMU), built once per module."""
    folder = tmp_path_factory.mktemp("plants")
    cache: dict = {}

    def get(name: str, force_max: float | None):
        key = (name, force_max)
        if key not in cache:
            model = VEHICLES[name](force_max=force_max)
            cache[key] = model, export_plant_fmu(
                model, folder / f"{name}_{'force' if force_max else 'seed'}.fmu")
        return cache[key]
    return get


@pytest.mark.parametrize("name,force_max", CASES)
def test_plant_fmu_is_valid_and_gives_the_native_record(plant, name, force_max):
    model, path = plant(name, force_max)
    assert validate(path) == []
    res = verify_plant(path, model, steps=300)
    assert res["passed"] and res["max_abs_error"] <= PLANT_TOLERANCE, res
    n_out = {"quarter": 11, "half": 24, "full": 42}[name]
    assert res["outputs"] == n_out                 # every output has a native counterpart


def _drive(path, model, steps=200, parameters=None, road=None, speed=1.0):
    """(FMU record, native record) on `road` (a class-E road if None) under the native closed
    loop of `model` (its settings replayed into the FMU)."""
    law = "lqr" if model.force_max is not None else "skyhook"
    road = paper_iso_road("E", np.random.default_rng(3)) if road is None else road
    rec = simulate(model, road, make_controller(law, vehicle=model), steps=steps, speed=speed)
    corners = tuple(getattr(model, "corner_names", ())) or ("",)
    x_r = rec.x_r[0].reshape(steps, -1)
    with PlantRun(path, x_r[0], parameters=parameters) as run:
        inputs = {n: (native_value(rec, n, corners) if not n.startswith("v_r") else
                      np.zeros(steps)) for n in run.inputs}
        if "x_r" in inputs and inputs["x_r"] is None:
            inputs["x_r"] = x_r[:, 0]
        return run.record(inputs), rec


@pytest.mark.parametrize("name,field,value,signal", [("quarter", "m_b", 400.0, "a_b"),
                                                     ("half", "m_s", 1300.0, "a_b"),
                                                     ("full", "I_y", 2000.0, "a_pitch")])
def test_parameters_are_live(plant, name, field, value, signal):
    _, path = plant(name, None)
    changed = VEHICLES[name](dataclasses.replace(VEHICLES[name]().params, **{field: value}))
    got, rec = _drive(path, changed, parameters={field: value})
    ref = getattr(rec, signal)[0]
    assert np.abs(got[signal] - ref).max() <= PLANT_TOLERANCE * max(1.0, np.abs(ref).max())
    default, _ = _drive(path, changed)             # the FMU's own defaults, same settings
    assert np.abs(default[signal] - ref).max() > 1e-3


def test_the_plant_fmu_keeps_iso_8855_on_two_tracks_with_the_seat_off_centre(plant):
    """The FMU's geometry is the native one in ISO 8855 (pitch nose down, roll right side
    down positive): the full car on a two-track road (it rolls) with the seat ahead of and
    left of the centre of gravity, set as FMU parameters, gives the native pitch, roll and
    seat signals."""
    from suspensionlab.roads import road_from_spec

    _, path = plant("full", None)
    seat = {"x_seat": 0.6, "y_seat": 0.35}
    model = VEHICLES["full"](dataclasses.replace(VEHICLES["full"]().params, **seat))
    road = road_from_spec("iso2:D", np.random.default_rng(4), length=60.0)
    got, rec = _drive(path, model, parameters=seat, road=road, speed=10.0)
    for signal in ("theta", "phi", "a_pitch", "a_roll", "a_seat", "phi_dot"):
        ref = np.asarray(getattr(rec, signal)[0])
        assert np.abs(ref).max() > 1e-4, signal              # the road excites it
        assert np.abs(got[signal] - ref).max() <= PLANT_TOLERANCE * max(1.0, np.abs(ref).max())


def test_model_description_names_units_and_structure(plant):
    _, path = plant("full", None)
    md = fmpy.read_model_description(str(path))
    by = {v.name: v for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    corners = ("fl", "fr", "rl", "rr")
    assert inputs == [*(f"x_r_{c}" for c in corners), *(f"v_r_{c}" for c in corners),
                      *(f"{k}_{c}" for c in corners for k in ("c_a", "k_a"))]
    assert (by["theta"].unit, by["theta_dot"].unit, by["z_w_fl_dot"].unit) == \
        ("rad", "rad/s", "m/s")
    assert (by["a_roll"].unit, by["I_x"].unit, by["tyre_force_rr"].unit) == \
        ("rad/s2", "kg.m2", "N")
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    assert deps["z"] == [] and deps["tyre_force_fl"] == ["v_r_fl", "x_r_fl"]
    assert deps["a_b"] == sorted(f"{k}_{c}" for c in corners for k in ("c_a", "k_a"))
    assert deps["a_b_mid"] == []
    assert float(by["k_a_max"].start) == 5000.0 and by["m_s"].variability == "fixed"
    md = fmpy.read_model_description(str(plant("quarter", 2000.0)[1]))
    assert [v.name for v in md.modelVariables if v.causality == "input"] == ["x_r", "v_r", "u"]
    assert float({v.name: v for v in md.modelVariables}["F_max"].start) == 2000.0


def test_bad_parameter_is_refused_with_its_rule(plant, capsys):
    _, path = plant("half", None)
    with pytest.raises(FMICallException):
        PlantRun(path, [0.0, 0.0], parameters={"m_s": -1.0})
    assert "m_s = -1: must be > 0" in capsys.readouterr().out


def test_export_plant_refuses_nonlinear_and_unknown(tmp_path):
    from suspensionlab.export.fmu_plant import plant_model
    from suspensionlab.vehicle.model import QuarterCar
    from suspensionlab.vehicle.params import PAPER

    nl = QuarterCar(dataclasses.replace(PAPER, nonlinear={"tyre_lift_off": True}))
    with pytest.raises(InputError, match="linear model"):
        plant_model(nl)
    with pytest.raises(InputError, match="quarter, half or full"):
        plant_model(object())
    assert not list(tmp_path.iterdir())


def test_export_command_plant(tmp_path, capsys):
    out = tmp_path / "half.fmu"
    assert main(["export", "--format", "fmu", "--vehicle", "half", "--set", "force_max=1500",
                 "--out", str(out), "--name", "half_car"]) == 0
    text = capsys.readouterr().out
    assert "no problems" in text and ": ok" in text and "max |FMU − native| = 0" in text
    md = fmpy.read_model_description(str(out))
    assert md.coSimulation.modelIdentifier == "half_car"
    assert float({v.name: v for v in md.modelVariables}["F_max"].start) == 1500.0


@pytest.mark.parametrize("args,message", [
    (["--vehicle", "bus"], "must be one of quarter, half, full"),
    (["--vehicle", "quarter", "--controller", "skyhook"], "not both"),
    (["--vehicle", "quarter", "--set", "m_b=-1"], "m_b"),
    (["--vehicle", "quarter", "--set", "nonlinear.tyre_lift_off=true"], "linear model"),
    (["--vehicle", "half", "--set", "m_b=300"], "FIELD=VALUE"),
    (["--set", "m_b=300"], "only with --vehicle"),
    (["--vehicle", "quarter", "--name", "9lives"], "C identifier"),
])
def test_export_command_plant_bad_input_exits_2(tmp_path, capsys, args, message):
    argv = ["export", "--format", "fmu", "--out", str(tmp_path / "p.fmu"), *args]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "p.fmu").exists()


def test_vehicle_only_with_format_fmu(tmp_path, capsys):
    assert main(["export", "--format", "c", "--vehicle", "quarter", "--out",
                 str(tmp_path)]) == 2
    assert "only with --format fmu" in capsys.readouterr().err
