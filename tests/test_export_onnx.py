"""ONNX export: the graph built from the numpy weights equals the numpy forward pass.

onnxruntime runs both files (dynamic batch and batch 1) on 10 000 float64 observations,
half inside the training range and half outside (`export.spec.sample_observations`); the
float64 graph against the float64 numpy policy to 1e-12, the float32 graph against the
policy as evaluated (float32 boundary) within its tolerance.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

pytest.importorskip("onnx", reason="the export extra (onnx) is not installed")
pytest.importorskip("onnxruntime", reason="the export extra (onnxruntime) is not installed")

import onnx  # noqa: E402

from suspensionlab.cli import main  # noqa: E402
from suspensionlab.controllers.policy import PRETRAINED_DIR, load_policy  # noqa: E402
from suspensionlab.export.onnx_export import OPSET, export_onnx, run_onnx  # noqa: E402
from suspensionlab.export.spec import (  # noqa: E402
    TRAINING_RANGE,
    ExportOptions,
    reference_forward,
)
from suspensionlab.export.verify import allowed, errors, observations_for  # noqa: E402
from suspensionlab.vehicle.params import action_to_actuator  # noqa: E402

POLICY = load_policy("pretrained")


def test_verification_observations_cover_inside_and_outside():
    obs = observations_for(POLICY, ExportOptions())
    assert obs.shape == (10_000, 6) and obs.dtype == np.float64
    assert np.mean(obs != obs.astype(np.float32)) > 0.99      # float32 cannot hold them
    z = np.abs(obs * POLICY.obs_scale).max(axis=1)
    assert np.all(z[:5000] <= TRAINING_RANGE)
    assert np.all(z[5000:] > TRAINING_RANGE) and z.max() >= 999.0


@pytest.mark.parametrize("normalise,actuator_map", [(True, False), (False, False),
                                                    (True, True), (False, True)])
def test_onnx_float64_matches_numpy_to_1e12(tmp_path, normalise, actuator_map):
    opts = ExportOptions(normalise=normalise, actuator_map=actuator_map)
    paths = export_onnx(POLICY, tmp_path, "p", opts, "float64")
    obs = observations_for(POLICY, opts)
    ref = reference_forward(POLICY, obs, opts, "float64")
    if actuator_map and normalise:   # the reference itself, against the library's map
        k_a, c_a = action_to_actuator(POLICY.replace(obs_dtype="float64").act(obs))
        assert np.allclose(ref, np.stack([c_a, k_a], axis=1), rtol=0, atol=1e-9)
    for key in ("dynamic", "batch1"):
        sub = obs if key == "dynamic" else obs[::5]            # batch 1: row by row
        err = errors(run_onnx(paths[key], sub), ref if key == "dynamic" else ref[::5], opts)
        assert err.max() <= 1e-12, (key, err.max())


def test_onnx_float32_within_its_tolerance(tmp_path):
    opts = ExportOptions()
    paths = export_onnx(POLICY, tmp_path, "p", opts, "float32")
    obs = observations_for(POLICY, opts)
    err = errors(run_onnx(paths["dynamic"], obs), reference_forward(POLICY, obs, opts,
                                                                    "float32"), opts)
    assert err[:5000].max() <= 1e-4                 # inside the training range
    assert np.all(err <= allowed(POLICY, obs, opts, "float32"))
    assert err.max() > 1e-9                          # it really ran in float32


def test_onnx_graph_shapes_and_opset(tmp_path):
    paths = export_onnx(POLICY, tmp_path, "p", ExportOptions(actuator_map=True), "float64")
    dyn, b1 = onnx.load(paths["dynamic"]), onnx.load(paths["batch1"])
    assert [o.version for o in dyn.opset_import if o.domain == ""] == [OPSET] == [17]
    dims = lambda v: [d.dim_param or d.dim_value for d in v.type.tensor_type.shape.dim]  # noqa
    assert dims(dyn.graph.input[0]) == ["batch", 6] and dims(dyn.graph.output[0]) == ["batch", 2]
    assert dims(b1.graph.input[0]) == [1, 6] and b1.graph.output[0].name == "actuator"
    import onnxruntime as ort

    sess = ort.InferenceSession(str(paths["batch1"]), providers=["CPUExecutionProvider"])
    with pytest.raises(Exception, match="(?i)dimension|shape"):
        sess.run(None, {"obs": np.zeros((2, 6))})
    # the weights are the policy file's, bit for bit
    w0 = onnx.numpy_helper.to_array(next(i for i in dyn.graph.initializer if i.name == "W0"))
    assert np.array_equal(w0, POLICY.weights[0])


def test_export_command_writes_files_and_manifest(tmp_path, capsys):
    out = tmp_path / "onnx"
    assert main(["export", "--controller", "pretrained", "--format", "onnx", "--out", str(out),
                 "--actuator-map"]) == 0
    assert "tolerance 1e-12: ok" in capsys.readouterr().out
    man = json.loads((out / "policy_manifest.json").read_text())
    src = PRETRAINED_DIR / "pretrained.safetensors"
    assert man["source"]["sha256"] == hashlib.sha256(src.read_bytes()).hexdigest()
    assert man["source"]["provenance"]["seed"] == 2
    assert man["command"].startswith("suspensionlab export --controller pretrained --format onnx")
    assert man["target"]["opset"] == 17 and man["target"]["output"] == "actuator"
    assert [r["unit"] for r in man["observation"]] == ["m/s"] * 6
    assert [r["obs_scale"] for r in man["observation"]] == POLICY.obs_scale.tolist()
    assert [(r["name"], r["unit"]) for r in man["output"]] == [("c_a", "N·s/m"), ("k_a", "N/m")]
    for f in man["files"]:
        assert hashlib.sha256((out / f["path"]).read_bytes()).hexdigest() == f["sha256"]
    v = man["verification"]
    assert v["passed"] and v["dynamic"]["observations"] == 10_000
    assert v["dynamic"]["max_abs_error"] <= 1e-12 and v["batch1"]["max_abs_error"] <= 1e-12
    assert v["dynamic"]["reference"].startswith("MLPPolicy.act with obs_dtype float64")


def test_export_authors_actor(tmp_path, authors_actor_path):
    assert main(["export", "--controller", str(authors_actor_path), "--format", "onnx",
                 "--out", str(tmp_path)]) == 0
    man = json.loads((tmp_path / "policy_manifest.json").read_text())
    assert man["network"]["obs_scale"] is None and man["verification"]["passed"]


@pytest.mark.parametrize("argv,needle", [
    (["--controller", "skyhook"], "classic law"),
    (["--controller", "missing.safetensors"], "not found"),
    (["--name", "9lives"], "--name"),
    (["--dtype", "float16"], "invalid choice"),
])
def test_export_rejects_bad_input(tmp_path, capsys, argv, needle):
    with_out = ["export", "--format", "onnx", "--out", str(tmp_path / "x"), *argv]
    try:
        code = main(with_out)
    except SystemExit as exc:                     # argparse's own choice errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()


def test_export_out_must_be_a_folder(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("")
    assert main(["export", "--format", "c", "--out", str(f)]) == 2
    assert "must be a folder" in capsys.readouterr().err
