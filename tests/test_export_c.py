"""C export: compiled with the system C compiler, equal to the numpy forward pass.

Skips only where no C compiler exists. Both variants (float64, float32) run on the
same 10 000 float64 observations as the ONNX test, inside and outside the training range:
``_f64`` against the float64 numpy policy to 1e-12, ``_f32`` against the policy as
evaluated (float32 boundary) to 1e-4.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from suspensionlab.cli import main
from suspensionlab.controllers.policy import load_policy
from suspensionlab.export.c_export import (
    CFLAGS,
    EVAL_HARNESS,
    compile_harness,
    export_c,
    find_compiler,
    run_harness,
)
from suspensionlab.export.spec import ExportOptions, reference_forward
from suspensionlab.export.verify import errors, observations_for

CC = find_compiler()
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler (CC, cc, gcc, clang) found")
POLICY = load_policy("pretrained")


@pytest.mark.parametrize("normalise,actuator_map", [(True, False), (False, False),
                                                    (True, True), (False, True)])
def test_c_matches_numpy(tmp_path, normalise, actuator_map):
    opts = ExportOptions(normalise=normalise, actuator_map=actuator_map)
    export_c(POLICY, tmp_path, "pol", opts)
    exe = compile_harness(tmp_path, "pol", EVAL_HARNESS, "harness")   # -Wall -Werror
    obs = observations_for(POLICY, opts)
    f64, f32 = run_harness(exe, obs)
    e64 = errors(f64, reference_forward(POLICY, obs, opts, "float64"), opts)
    e32 = errors(f32, reference_forward(POLICY, obs, opts, "float32"), opts)
    assert e64.max() <= 1e-12, e64.max()
    assert e32.max() <= 1e-4, e32.max()
    assert e32.max() > 1e-9                   # the float32 path really is float32


def test_c_is_dependency_free_and_allocation_free(tmp_path):
    files = export_c(POLICY, tmp_path, "pol", ExportOptions(actuator_map=True))
    src = files["source"].read_text()
    assert re.findall(r"#include\s*[<\"]([^>\"]+)", src) == ["pol.h", "math.h"]
    for word in ("malloc", "calloc", "free(", "printf", "exp(", "static double",
                 "static float"):
        assert word not in src
    obj = tmp_path / "pol.o"
    subprocess.run([CC, *CFLAGS, "-c", str(files["source"]), "-o", str(obj)], check=True)
    if shutil.which("nm") is None:
        pytest.skip("nm not found: cannot list the object's undefined symbols")
    undefined = subprocess.run(["nm", "-u", str(obj)], capture_output=True, text=True,
                               check=True).stdout.split()
    assert sorted(s for s in undefined if s != "U") == ["tanh", "tanhf"]
    defined = subprocess.run(["nm", "-g", "--defined-only", str(obj)], capture_output=True,
                             text=True, check=True).stdout
    assert sorted(line.split()[-1] for line in defined.splitlines()) == ["pol_f32", "pol_f64"]


def test_c_weights_round_trip_exactly(tmp_path):
    files = export_c(POLICY, tmp_path, "pol", ExportOptions())
    src = files["source"].read_text()
    body = src.split("static const double W1_f64[16][16] = {", 1)[1].split("};", 1)[0]
    w = np.array([float(v) for v in re.findall(r"[-+0-9.eE]+", body)]).reshape(16, 16)
    assert np.array_equal(w, POLICY.weights[1])
    body32 = src.split("static const float W1_f32[16][16] = {", 1)[1].split("};", 1)[0]
    w32 = np.array([np.float32(v.rstrip("f")) for v in re.findall(r"[-+0-9.eE]+f", body32)])
    assert np.array_equal(w32.reshape(16, 16), POLICY.weights[1].astype(np.float32))


def test_export_command_c(tmp_path, capsys):
    assert main(["export", "--format", "c", "--out", str(tmp_path), "--name", "sl_policy",
                 "--no-normalise"]) == 0
    assert "FAILED" not in capsys.readouterr().out
    man = json.loads((tmp_path / "sl_policy_manifest.json").read_text())
    assert {f["path"] for f in man["files"]} == {"sl_policy.h", "sl_policy.c"}
    assert man["options"]["normalisation_inside"] is False
    assert man["target"]["libm"] == ["tanh", "tanhf"]
    v = man["verification"]
    assert v["passed"] and v["f64"]["max_abs_error"] <= 1e-12
    assert v["f32"]["max_abs_error"] <= 1e-4
    header = (tmp_path / "sl_policy.h").read_text()
    assert "#define SL_POLICY_NORMALISATION_INSIDE 0" in header
    assert "void sl_policy_f32(const float obs[SL_POLICY_N_OBS]" in header
