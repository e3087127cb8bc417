"""Controller FMUs checked with a real FMI implementation (FMPy, the ``fmi`` extra).

FMPy's validator finds no problem in any exported FMU; driven by FMPy on the observations
of real closed-loop simulations, the FMU gives the numpy controller's setting to 1e-12 in
action units (the laws: exactly); its parameters are live; it follows the FMI 2.0 state
machine; its sources build warning-free and against the standard's own headers; the CLI
writes it and refuses bad input with one line. Skips where FMPy or a C compiler is missing.
"""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

from suspensionlab.cli import main  # noqa: E402
from suspensionlab.common.validation import InputError  # noqa: E402
from suspensionlab.controllers.policy import MLPPolicy  # noqa: E402
from suspensionlab.controllers.registry import make_controller  # noqa: E402
from suspensionlab.export import c_export  # noqa: E402
from suspensionlab.export.c_export import CFLAGS, find_compiler  # noqa: E402
from suspensionlab.export.fmu import platform_folder  # noqa: E402
from suspensionlab.export.fmu_check import (  # noqa: E402
    TOLERANCE,
    ControllerRun,
    action_units,
    run_controller,
    validate,
)
from suspensionlab.export.fmu_controller import (  # noqa: E402
    LAWS,
    export_controller_fmu,
    input_variables,
    reference_outputs,
)
from suspensionlab.roads.paper import PAPER_DT, paper_hump_road, paper_iso_road  # noqa: E402
from suspensionlab.rollout.simulate import simulate  # noqa: E402
from suspensionlab.vehicle.params import QuarterCarParams, action_to_actuator  # noqa: E402

pytestmark = pytest.mark.skipif(find_compiler() is None,
                                reason="no C compiler (CC, cc, gcc, clang) found")
POLICIES = ("pretrained", "pretrained-preview")
SPECS = (*POLICIES, *LAWS)
HEADERS = Path(fmpy.__file__).parent / "c-code"
"""The FMI 2.0 headers FMPy ships (fmi2Functions.h, ...; 2-clause BSD, Modelica Association)."""
FMI2_CS_API = sorted(
    f"fmi2{n}" for n in (
        "GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment "
        "EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger "
        "GetBoolean GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate "
        "FreeFMUstate SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate "
        "GetDirectionalDerivative SetRealInputDerivatives GetRealOutputDerivatives DoStep "
        "CancelStep GetStatus GetRealStatus GetIntegerStatus GetBooleanStatus "
        "GetStringStatus").split())
"""The FMI 2.0 common and Co-Simulation functions: exactly what the binary exports."""


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    """spec → the path of its FMU, built once per module."""
    folder = tmp_path_factory.mktemp("fmus")
    cache: dict[str, Path] = {}

    def get(spec: str) -> Path:
        if spec not in cache:
            cache[spec] = export_controller_fmu(spec, folder / f"{spec}.fmu", "ctl")
        return cache[spec]
    return get


class Recorder:
    """A controller that keeps every observation it is given (the closed loop's inputs)."""

    def __init__(self, controller) -> None:
        self.controller = controller
        self.observation = controller.observation
        self.seen: list[np.ndarray] = []

    def reset(self, n, rng=None) -> None:
        self.controller.reset(n, rng)

    def act(self, obs):
        self.seen.append(np.array(obs))
        return self.controller.act(obs)


def closed_loop(spec: str, steps: int = 300):
    """(observations (steps·2, d), settings applied (steps·2, 2) = (k_a, c_a)) of the
    controller on a class-E road and the paper's hump, step-major."""
    rec = Recorder(make_controller(spec))
    roads = [paper_iso_road("E", np.random.default_rng(7)), paper_hump_road()]
    out = simulate(None, roads, rec, steps=steps)
    applied = np.stack([out.k_a.T.reshape(-1), out.c_a.T.reshape(-1)], axis=-1)
    return np.concatenate(rec.seen), applied


@pytest.mark.parametrize("spec", SPECS)
def test_fmpy_validation_finds_no_problem(fmu, spec):
    assert validate(fmu(spec)) == []


@pytest.mark.parametrize("spec", SPECS)
def test_fmu_in_fmpy_gives_the_closed_loops_setting(fmu, spec):
    obs, applied = closed_loop(spec)
    out = run_controller(fmu(spec), obs)
    ref = reference_outputs(spec, obs)
    err = np.abs(action_units(out) - action_units(ref)).max()
    assert err <= TOLERANCE, err
    assert np.abs(action_units(out) - action_units(applied)).max() <= TOLERANCE
    if spec in LAWS:
        assert np.array_equal(out, ref)          # operation for operation as numpy
    if spec != "passive":
        assert np.ptp(out[:, 1]) > 100.0         # the damping really moves over the run
    if spec == "pretrained":                     # and so does its stiffness (the preview
        assert np.ptp(out[:, 0]) > 1000.0        # policy keeps k_a near k_a_min)


@pytest.mark.parametrize("spec", ["pretrained", "skyhook-stiffness"])
def test_the_bounds_are_live_parameters(fmu, spec):
    obs, _ = closed_loop(spec, steps=100)
    params = QuarterCarParams(c_a_min=-200.0, c_a_max=450.0, k_a_min=-1000.0, k_a_max=3000.0)
    with ControllerRun(fmu(spec), parameters={"c_a_min": -200.0, "c_a_max": 450.0,
                                              "k_a_min": -1000.0, "k_a_max": 3000.0}) as run:
        out = run.outputs_for(obs)
    if spec in LAWS:
        k_a, c_a = make_controller(spec, params).actuator(obs)
    else:
        k_a, c_a = action_to_actuator(make_controller(spec).act(obs), params)
    assert np.abs(out - np.stack([k_a, c_a], axis=-1)).max() <= 1e-9
    assert out[:, 1].max() <= 450.0 and out[:, 1].min() >= -200.0
    assert np.abs(out - reference_outputs(spec, obs)).max() > 10.0


def test_fmpy_simulate_fmu_holds_the_setting_over_each_step(fmu):
    """FMPy's own master: inputs set at t_k, the output recorded at t_(k+1) is the setting
    computed at t_k (a sampled-data controller, the output held over the step)."""
    obs, _ = closed_loop("pretrained", steps=150)
    obs = obs[::2]                                   # one car
    names = [v.name for v in input_variables("paper")]
    signals = np.zeros(len(obs), dtype=[("time", float)] + [(n, float) for n in names])
    signals["time"] = PAPER_DT * np.arange(len(obs))
    for i, n in enumerate(names):
        signals[n] = obs[:, i]
    res = fmpy.simulate_fmu(str(fmu("pretrained")), stop_time=PAPER_DT * (len(obs) - 1),
                            output_interval=PAPER_DT, input=signals, output=["k_a", "c_a"])
    out = np.stack([res["k_a"], res["c_a"]], axis=-1)
    ref = reference_outputs("pretrained", obs)
    assert np.abs(action_units(out[1:]) - action_units(ref[:-1])).max() <= TOLERANCE
    assert np.abs(action_units(out[0]) - action_units(ref[0])).max() <= TOLERANCE


def test_model_description_names_units_and_structure(fmu):
    md = fmpy.read_model_description(str(fmu("pretrained-preview")))
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    assert [v.name for v in inputs[:6]] == ["x_b", "x_w", "v_b", "v_w", "x_r", "v_r"]
    assert [v.name for v in inputs[6:]] == [f"p_{j}" for j in range(1, 101)]
    assert [v.unit for v in inputs[:6]] == ["m", "m", "m/s", "m/s", "m", "m/s"]
    assert {v.unit for v in inputs[6:]} == {"m"}
    by_name = {v.name: v for v in md.modelVariables}
    assert (by_name["k_a"].unit, by_name["c_a"].unit) == ("N/m", "N.s/m")
    assert float(by_name["k_a_max"].start) == 5000.0 and by_name["c_a_min"].unit == "N.s/m"
    assert by_name["k_a_min"].causality == "parameter" and by_name["k_a_min"].variability == \
        "fixed"
    assert {u.variable.name for u in md.outputs} == {"k_a", "c_a"}
    assert all(len(u.dependencies) == 106 for u in md.outputs)
    md = fmpy.read_model_description(str(fmu("skyhook")))
    paper = [v.name for v in md.modelVariables if v.causality == "input"]
    assert paper == ["v_b", "v_w", "v_r", "prev_v_b", "prev_v_w", "prev_v_r"]
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    assert deps == {"k_a": [], "c_a": ["v_b", "v_w"]}
    assert float({v.name: v for v in md.modelVariables}["c_sky"].start) == \
        make_controller("skyhook").c_sky
    assert md.coSimulation.modelIdentifier == "ctl"
    assert float(md.defaultExperiment.stepSize) == PAPER_DT


def test_export_is_reproducible_and_the_guid_follows_the_weights(fmu, tmp_path):
    again = export_controller_fmu("pretrained", tmp_path / "again.fmu", "ctl")
    with zipfile.ZipFile(fmu("pretrained")) as a, zipfile.ZipFile(again) as b:
        texts = [n for n in a.namelist() if not n.startswith("binaries/")]
        assert sorted(a.namelist()) == sorted(b.namelist())
        assert all(a.read(n) == b.read(n) for n in texts)
        folder, suffix = platform_folder()
        assert f"binaries/{folder}/ctl{suffix}" in a.namelist()
        assert {"sources/fmi2_cs.c", "sources/model.c", "sources/model.h",
                "sources/ctl_policy.c", "sources/ctl_policy.h"} <= set(a.namelist())
    guids = {fmpy.read_model_description(str(fmu(s))).guid for s in SPECS}
    assert len(guids) == len(SPECS)


def _slave(path: Path, tmp_path: Path, guid: str | None = None) -> tuple[FMU2Slave, dict]:
    md = fmpy.read_model_description(str(path))
    folder = tmp_path / "unzipped"
    fmpy.extract(str(path), str(folder))
    slave = FMU2Slave(guid=guid or md.guid, unzipDirectory=str(folder),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="test")
    return slave, {v.name: v.valueReference for v in md.modelVariables}


def test_fmi_state_machine_and_errors(fmu, tmp_path, capsys):
    path = fmu("skyhook")
    wrong, _ = _slave(path, tmp_path / "a", guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="instantiate"):
        wrong.instantiate()
    assert "does not match" in capsys.readouterr().out

    s, vr = _slave(path, tmp_path / "b")
    s.instantiate()
    with pytest.raises(FMICallException):
        s.doStep(0.0, 0.01)                       # not in step mode yet
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr["c_a_min"]], [700.0])           # above c_a_max
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    assert "c_a_min = 700: must be <= c_a_max" in capsys.readouterr().out
    s.reset()                                     # back to the start values
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    assert s.getReal([vr["c_a_min"]]) == [-600.0]
    s.exitInitializationMode()
    for call in (lambda: s.setReal([vr["c_a"]], [1.0]),          # an output
                 lambda: s.setReal([vr["c_sky"]], [1.0]),        # fixed, after init
                 lambda: s.setReal([10_000], [1.0]),             # no such variable
                 lambda: s.doStep(0.5, 0.01),                    # not the FMU's time
                 lambda: s.setRealInputDerivatives([vr["v_b"]], [1], [0.0])):
        with pytest.raises(FMICallException):
            call()
    assert s.getInteger([]) == [] and s.getBoolean([]) == []
    s.setReal([vr["v_b"], vr["v_w"]], [0.3, -0.1])
    first = s.getReal([vr["k_a"], vr["c_a"]])
    assert first == reference_outputs("skyhook", np.array([[0.3, -0.1, 0, 0, 0, 0]])).tolist()[0]
    s.doStep(0.0, 0.01)
    saved = s.getFMUstate()
    blob = s.serializeFMUstate(saved)
    s.setReal([vr["v_b"]], [0.01])
    s.doStep(0.01, 0.01)
    assert s.getReal([vr["c_a"]]) != first[1:]
    restored = s.deSerializeFMUstate(blob)
    s.setFMUstate(restored)
    assert s.getReal([vr["k_a"], vr["c_a"]]) == first
    assert s.getRealStatus(fmpy.fmi2.fmi2LastSuccessfulTime) == pytest.approx(0.01)
    s.freeFMUstate(saved)
    s.freeFMUstate(restored)
    s.setReal([vr["v_b"]], [float("nan")])
    with pytest.raises(FMICallException):
        s.getReal([vr["c_a"]])
    assert "v_b = nan: must be finite" in capsys.readouterr().out
    s.terminate()
    s.freeInstance()


@pytest.mark.parametrize("spec", ["pretrained", "hybrid"])
def test_sources_build_warning_free_and_against_the_standard_headers(fmu, tmp_path, spec):
    with zipfile.ZipFile(fmu(spec)) as z:
        z.extractall(tmp_path)
    src = sorted(str(p) for p in (tmp_path / "sources").glob("*.c"))
    cc = find_compiler()
    for extra in ((), ("-DSUSPENSIONLAB_FMI2_HEADERS", "-I", str(HEADERS))):
        subprocess.run([cc, *CFLAGS, "-fPIC", "-shared", "-fvisibility=hidden", *extra,
                        "-I", str(tmp_path / "sources"), *src, "-o", str(tmp_path / "x.so"),
                        "-lm"], check=True, capture_output=True)
    if subprocess.run(["nm", "--version"], capture_output=True).returncode != 0:
        pytest.skip("nm not found: cannot list the binary's exported symbols")
    folder, suffix = platform_folder()
    binary = tmp_path / "binaries" / folder / f"ctl{suffix}"
    listed = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True,
                            text=True, check=True).stdout
    assert sorted(line.split()[-1] for line in listed.splitlines()) == FMI2_CS_API


def test_refused_controllers_and_no_compiler(tmp_path, monkeypatch):
    with pytest.raises(InputError, match="no closed form"):
        export_controller_fmu("lqr", tmp_path / "l.fmu")
    half = MLPPolicy([np.zeros((4, 12))], [np.zeros(4)], vehicle="half", name="half")
    half.save(tmp_path / "half.safetensors")
    with pytest.raises(InputError, match="quarter-car"):
        export_controller_fmu(str(tmp_path / "half.safetensors"), tmp_path / "h.fmu")
    monkeypatch.setattr(c_export, "find_compiler", lambda: None)
    with pytest.raises(InputError, match="no C compiler found"):
        export_controller_fmu("skyhook", tmp_path / "s.fmu")
    assert not (tmp_path / "s.fmu").exists()


def test_export_command_fmu(tmp_path, capsys):
    out = tmp_path / "deep" / "pretrained.fmu"
    assert main(["export", "--format", "fmu", "--controller", "pretrained", "--out", str(out),
                 "--name", "suspension_policy"]) == 0
    text = capsys.readouterr().out
    assert str(out) in text and "no problems" in text and ": ok" in text
    assert fmpy.read_model_description(str(out)).coSimulation.modelIdentifier == \
        "suspension_policy"


@pytest.mark.parametrize("args,message", [
    (["--controller", "no-such-policy"], "not found"),
    (["--controller", "lqr"], "no closed form"),
    (["--out", "FOLDER"], "is a folder"),
    (["--out", "x.zip"], "must end in .fmu"),
    (["--dtype", "float32"], "do not apply"),
    (["--name", "9lives"], "C identifier"),
])
def test_export_command_fmu_bad_input_exits_2(tmp_path, capsys, args, message):
    base = {"--controller": "skyhook", "--out": str(tmp_path / "s.fmu")}
    extra = []
    for k, v in zip(args[::2], args[1::2], strict=True):
        if k in base:
            base[k] = str(tmp_path) if v == "FOLDER" else str(tmp_path / v) if k == "--out" \
                else v
        else:
            extra += [k, v]
    argv = ["export", "--format", "fmu", *[x for kv in base.items() for x in kv], *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err
