"""A vehicle FMU in the closed loop (`vehicle.fmu_vehicle`), checked by a round trip.

The project's plant FMU (`export --format fmu --vehicle ...`) stepped through FMPy by
`FmuVehicle` must give the native model's records, metrics and comparison: the FMU is an
independent C transcription of the equations, driven through a different path (FMI calls
per car, the state held in the FMU), so agreement cannot come from sharing code.
Tolerance 1e-9 relative to max(1, |signal|); measured 0.0 everywhere. A map that does not
match the FMU, or an FMU without this platform's binary, is refused in one line.
"""

from __future__ import annotations

import json
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fmpy")

from suspensionlab.cli import main  # noqa: E402
from suspensionlab.common.validation import InputError  # noqa: E402
from suspensionlab.controllers.registry import make_controller  # noqa: E402
from suspensionlab.evaluation.protocols import run_scenario, scenarios  # noqa: E402
from suspensionlab.evaluation.runner import evaluate  # noqa: E402
from suspensionlab.export.c_export import find_compiler  # noqa: E402
from suspensionlab.export.fmu_plant import export_plant_fmu  # noqa: E402
from suspensionlab.roads.paper import paper_hump_road, paper_iso_road  # noqa: E402
from suspensionlab.rollout.engine import Rollout  # noqa: E402
from suspensionlab.rollout.simulate import simulate  # noqa: E402
from suspensionlab.vehicle.fmu_vehicle import FmuVehicle  # noqa: E402
from suspensionlab.vehicle.registry import VEHICLES, make_vehicle  # noqa: E402

pytestmark = pytest.mark.skipif(find_compiler() is None,
                                reason="no C compiler (CC, cc, gcc, clang) found")
TOL = 1e-9
"""Allowed |FMU − native| relative to max(1, |signal|)."""


def worst(a: dict, b: dict) -> float:
    """Largest relative difference over the signals of two records (same names)."""
    assert set(a) == set(b), set(a) ^ set(b)
    return max(float(np.abs(np.asarray(a[k]) - np.asarray(b[k])).max()
                     / max(1.0, float(np.abs(np.asarray(a[k])).max()))) for k in a)


@pytest.fixture(scope="module")
def plant_map(tmp_path_factory):
    """(vehicle, force_max) → the TOML map of its plant FMU (two lines), built once."""
    folder = tmp_path_factory.mktemp("vehicle_fmus")
    cache: dict = {}

    def get(name: str, force_max: float | None = None) -> Path:
        key = (name, force_max)
        if key not in cache:
            stem = f"{name}_{'force' if force_max else 'seed'}"
            export_plant_fmu(VEHICLES[name](force_max=force_max), folder / f"{stem}.fmu")
            text = f'fmu = "{stem}.fmu"\nvehicle = "{name}"\n'
            if force_max:
                text += f"force_max = {force_max}\n"
            (folder / f"{stem}.toml").write_text(text)
            cache[key] = folder / f"{stem}.toml"
        return cache[key]
    return get


@pytest.mark.parametrize("name,force_max,law", [("quarter", None, "pretrained"),
                                                ("quarter", 2000.0, "lqr"),
                                                ("half", None, "skyhook"),
                                                ("full", None, "modal-skyhook"),
                                                ("full", 2000.0, "lqr")])
def test_our_controller_on_our_plant_through_the_fmu_is_the_native_loop(plant_map, name,
                                                                        force_max, law):
    native = VEHICLES[name](force_max=force_max)
    fmu = FmuVehicle(plant_map(name, force_max))
    roads = [paper_iso_road("E", np.random.default_rng(5)), paper_hump_road()]
    for dense, substeps in ((True, 1), (False, 2)):
        a = simulate(native, roads, make_controller(law, vehicle=native), steps=250,
                     dense=dense, substeps=substeps)
        b = simulate(fmu, roads, make_controller(law, vehicle=fmu), steps=250, dense=dense,
                     substeps=substeps)
        assert worst(a.signals, b.signals) <= TOL
        assert np.abs(a.rewards - b.rewards).max() <= TOL
        assert np.ptp(a.x_b if name == "quarter" else a.z) > 1e-3    # the car really moves


def test_paper_protocol_and_standard_cells_give_the_native_metrics(plant_map):
    native, fmu = VEHICLES["quarter"](), make_vehicle(str(plant_map("quarter")))
    a = evaluate(make_controller("pretrained"), "paper", k=1, vehicle=native)
    b = evaluate(make_controller("pretrained"), "paper", k=1, vehicle=fmu)
    for ra, rb in zip(a.results, b.results, strict=True):
        assert worst(ra.metrics, rb.metrics) <= TOL
    cells = [sc for sc in scenarios("standard", 1) if sc.name in ("iso_E@30", "hump@5")]
    assert len(cells) == 2 and cells[0].substeps == 10
    for sc in cells:                                 # 10 road sub-steps per control step
        ra = run_scenario(make_controller("lqr"), sc, native)
        rb = run_scenario(make_controller("lqr"), sc, fmu)
        assert worst(ra.signals, rb.signals) <= TOL


def test_compare_on_the_fmu_is_compare_on_the_native_car(plant_map, tmp_path, capsys):
    out = {}
    for vehicle in ("half", str(plant_map("half"))):
        path = tmp_path / f"{len(out)}.json"
        assert main(["compare", "--vehicle", vehicle, "--controllers", "passive,skyhook,lqr",
                     "--k", "1", "--json", str(path)]) == 0
        out[vehicle] = json.loads(path.read_text())
    capsys.readouterr()
    a, b = out.values()
    numbers = re.compile(r"-?\d+\.\d+(?:e-?\d+)?")

    def values(d):
        return [float(x) for x in numbers.findall(json.dumps(d["scenarios"]))]
    va, vb = values(a), values(b)
    assert "vehicle_fmu" not in a and b["vehicle_fmu"]["map"] == str(plant_map("half"))
    assert a["params"] == b["params"]
    assert len(va) == len(vb) > 20
    assert max(abs(x - y) / max(1.0, abs(x)) for x, y in zip(va, vb, strict=True)) <= TOL


def test_the_fmu_holds_the_state_and_refuses_what_needs_copies(plant_map):
    fmu = FmuVehicle(plant_map("quarter"))
    s = fmu.initial_state(np.zeros(3))
    setting = np.zeros((3, 2))
    x = np.zeros((3, 1, 1))
    s1 = fmu.step(s, setting, x + 0.01, None, 0.01)
    with pytest.raises(ValueError, match="not the one its FMU instances hold"):
        fmu.step(s, setting, x, None, 0.01)           # the old state: the FMU moved on
    assert fmu.step(s1, setting, x, None, 0.01).shape == (3, 4)
    loop = Rollout(fmu, 2, 0.01, 10)
    with pytest.raises(ValueError, match="no per-car parameters"):
        loop.set_params(np.array([0]), [fmu.params])
    with pytest.raises(InputError, match="oracle"):
        from suspensionlab.evaluation.compare import compare
        compare(["oracle:v_b"], "paper", 1, vehicle=fmu)
    with pytest.raises(InputError, match="robustness"):
        from suspensionlab.evaluation.robustness import evaluate_robustness
        evaluate_robustness(make_controller("passive"), 1, fmu)


def _renamed(src: Path, dst: Path, names: dict[str, str]) -> Path:
    """A copy of FMU `src` with variables renamed in its modelDescription.xml (the value
    references, hence the binary, unchanged): a stand-in for a user's FMU."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                for old, new in names.items():
                    text = text.replace(f'name="{old}"', f'name="{new}"')
                data = text.encode()
            zout.writestr(item, data)
    return dst


def test_a_map_renames_variables_and_sets_parameters(plant_map, tmp_path):
    src = plant_map("quarter").with_suffix(".fmu")
    _renamed(src, tmp_path / "user.fmu", {"x_r": "road_z", "a_b": "body_acc", "m_b": "mass"})
    (tmp_path / "user.toml").write_text(
        'fmu = "user.fmu"\nvehicle = "quarter"\n[design]\nm_b = 350.0\n'
        '[parameters]\nmass = 350.0\n[variables]\nx_r = "road_z"\na_b = "body_acc"\n')
    fmu = FmuVehicle(tmp_path / "user.toml")
    native = VEHICLES["quarter"](fmu.params)
    assert fmu.params.m_b == 350.0
    road = paper_iso_road("E", np.random.default_rng(2))
    a = simulate(native, road, make_controller("lqr", vehicle=native), steps=200)
    b = simulate(fmu, road, make_controller("lqr", vehicle=fmu), steps=200)
    assert worst(a.signals, b.signals) <= TOL


def test_without_mid_step_outputs_true_time_is_the_end_point_mean(plant_map, tmp_path):
    src = plant_map("quarter").with_suffix(".fmu")
    _renamed(src, tmp_path / "nomid.fmu", {"a_b_mid": "other"})
    (tmp_path / "nomid.toml").write_text('fmu = "nomid.fmu"\nvehicle = "quarter"\n')
    road = paper_iso_road("E", np.random.default_rng(2))
    a = simulate(VEHICLES["quarter"](), road, make_controller("skyhook"), steps=300)
    b = simulate(FmuVehicle(tmp_path / "nomid.toml"), road, make_controller("skyhook"),
                 steps=300)
    assert worst({k: v for k, v in a.signals.items() if k != "a_b_dense"},
                 {k: v for k, v in b.signals.items() if k != "a_b_dense"}) <= TOL
    err = np.abs(a.a_b_dense - b.a_b_dense)
    rms = np.sqrt(np.mean(a.a_b_dense ** 2))
    assert 0.0 < err.max() and np.sqrt(np.mean(err ** 2)) < 0.005 * rms    # measured 0.002


def _no_binary(src: Path, dst: Path) -> Path:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            if not item.filename.startswith("binaries/"):
                zout.writestr(item, zin.read(item.filename))
            else:
                zout.writestr(item.filename.replace("linux64", "win64").replace(".so", ".dll"),
                              b"")
    return dst


@pytest.mark.parametrize("text,message", [
    ('fmu = "q.fmu"\nvehicle = "quarter"\nspeed = 3\n', "key 'speed': must be one of"),
    ('fmu = "q.fmu"\nvehicle = "bus"\n', "vehicle = 'bus': must be one of quarter"),
    ('fmu = "missing.fmu"\nvehicle = "quarter"\n', "no such file"),
    ('fmu = "q.fmu"\nvehicle = "quarter"\n[variables]\nspeed = "x"\n',
     "[variables] 'speed': not a signal of the quarter layout"),
    ('fmu = "q.fmu"\nvehicle = "quarter"\n[variables]\nx_r = "road"\n',
     "x_r = 'road': q.fmu has no such variable (its inputs: x_r, v_r, k_a, c_a)"),
    ('fmu = "q.fmu"\nvehicle = "quarter"\n[variables]\nx_r = "x_b"\n',
     "x_r = 'x_b': is a Real output of q.fmu; must be a Real input"),
    ('fmu = "q.fmu"\nvehicle = "half"\n', "x_r_f = 'x_r_f': q.fmu has no such variable"),
    ('fmu = "q.fmu"\nvehicle = "quarter"\nforce_max = 900.0\n', "u = 'u': q.fmu has no such"),
    ('fmu = "q.fmu"\nvehicle = "quarter"\n[parameters]\nm_s = 1.0\n',
     "[parameters] 'm_s': not a parameter of q.fmu"),
    ('fmu = "q.fmu"\nvehicle = "quarter"\n[design]\nm_s = 1.0\n',
     "[design] 'm_s': not a field of QuarterCarParams"),
    ('fmu = "q.fmu"\nvehicle = "quarter"\n[design]\nm_b = -1.0\n', "m_b = -1"),
    ('fmu = "nobin.fmu"\nvehicle = "quarter"\n',
     "nobin.fmu has no binary for this platform (binaries/linux64/plant.so; it has: win64)"),
    ('fmu = "q.fmu"\nvehicle = quarter\n', "not a TOML file"),
])
def test_a_bad_map_is_one_line_and_the_cli_exits_2(plant_map, tmp_path, capsys, text,
                                                   message):
    src = plant_map("quarter").with_suffix(".fmu")
    (tmp_path / "q.fmu").write_bytes(src.read_bytes())
    _no_binary(src, tmp_path / "nobin.fmu")
    (tmp_path / "bad.toml").write_text(text)
    with pytest.raises(InputError) as err:
        FmuVehicle(tmp_path / "bad.toml")
    if "linux64" in message and "linux64" not in str(err.value):
        pytest.skip("this platform's binary folder is not linux64")
    assert message in str(err.value) and "\n" not in str(err.value), str(err.value)
    assert main(["simulate", "--vehicle", str(tmp_path / "bad.toml"), "--road", "hump",
                 "--duration", "0.1"]) == 2
    line = capsys.readouterr().err.strip()
    assert message in line and "\n" not in line and "Traceback" not in line
