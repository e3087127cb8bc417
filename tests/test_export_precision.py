"""The export's precision: the float64 path end to end, and the figures the docs state.

`MLPPolicy(obs_dtype="float64")` takes float64 observations as given; the default rounds them
to float32 (as trained, as `evaluate` runs it). The float64 ONNX graph and the C ``_f64``
function agree with the first to 1e-12 on float64 inputs; the float32 paths with the second
within their tolerance. docs/guide/export.md states each figure ("Equivalence with numpy");
this file measures every row of that table and fails when a stated figure is more than a
factor of 10 off the measurement, or a measurement breaks the stated tolerance.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.controllers.policy import load_policy
from suspensionlab.export.c_export import EVAL_HARNESS, compile_harness, export_c, find_compiler
from suspensionlab.export.c_export import run_harness as run_c
from suspensionlab.export.spec import ExportOptions, reference_forward
from suspensionlab.export.verify import boundary_gap, errors, observations_for

DOC = Path(__file__).resolve().parents[1] / "docs" / "guide" / "export.md"
POLICY = load_policy("pretrained")
FLOOR = 1e-15
"""Figures below this are rounding noise of float64: compared as FLOOR."""


def test_the_float64_policy_takes_its_inputs_as_given():
    obs = observations_for(POLICY, ExportOptions())[:200]
    as_evaluated, f64 = POLICY, POLICY.replace(obs_dtype="float64")
    assert as_evaluated.obs_dtype == "float32"                       # the default
    assert np.array_equal(as_evaluated.act(obs), f64.act(obs.astype(np.float32)))
    # by hand, in float64: obs·obs_scale → relu layers → tanh
    x = obs * POLICY.obs_scale
    for i, (w, b) in enumerate(zip(POLICY.weights, POLICY.biases, strict=True)):
        x = x @ w.T + b
        x = np.tanh(x) if i == len(POLICY.weights) - 1 else np.maximum(x, 0.0)
    assert np.array_equal(f64.act(obs), x)
    assert 1e-7 < np.abs(as_evaluated.act(obs) - x).max() < 1e-4      # the float32 rounding
    with pytest.raises(InputError, match="obs_dtype 'float16': must be float32 or float64"):
        POLICY.replace(obs_dtype="float16")


def stated_figures() -> dict[str, tuple[float, float, str]]:
    """{path: (inside, outside, tolerance)} of the docs' equivalence table."""
    text = DOC.read_text(encoding="utf-8")
    section = text.split("### Equivalence with numpy", 1)[1].split("\n### ", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        if len(cells) == 4 and " / " in cells[2] and not cells[2].startswith("max"):
            inside, outside = (float(v) for v in cells[2].split(" / "))
            rows[cells[0]] = (inside, outside, cells[3])
    return rows


def _halves(err: np.ndarray) -> tuple[float, float]:
    half = len(err) // 2                  # sample_observations: inside first
    return float(err[:half].max()), float(err[half:].max())


def _onnx(tmp: Path, opts: ExportOptions, dtype: str, both: bool = False):
    pytest.importorskip("onnxruntime", reason="the export extra (onnxruntime) is not installed")
    from suspensionlab.export.onnx_export import export_onnx, run_onnx

    paths = export_onnx(POLICY, tmp / f"onnx_{dtype}_{opts.actuator_map}", "p", opts, dtype)
    obs = observations_for(POLICY, opts)
    ref = reference_forward(POLICY, obs, opts, dtype)
    err = errors(run_onnx(paths["dynamic"], obs), ref, opts)
    if both:                              # the batch-1 graph, row by row
        err = np.maximum(err, errors(run_onnx(paths["batch1"], obs), ref, opts))
    return _halves(err)


def _c(tmp: Path, variant: str):
    if find_compiler() is None:
        pytest.skip("no C compiler (CC, cc, gcc, clang) found")
    opts = ExportOptions()
    d = tmp / "c"
    export_c(POLICY, d, "policy", opts)
    obs = observations_for(POLICY, opts)
    f64, f32 = run_c(compile_harness(d, "policy", EVAL_HARNESS, "harness"), obs)
    out, precision = (f64, "float64") if variant == "f64" else (f32, "float32")
    return _halves(errors(out, reference_forward(POLICY, obs, opts, precision), opts))


MEASURE = {
    "ONNX float64, dynamic batch and batch 1":
        lambda tmp: _onnx(tmp, ExportOptions(), "float64", both=True),
    "ONNX float64 with the actuator map":
        lambda tmp: _onnx(tmp, ExportOptions(actuator_map=True), "float64"),
    "C float64 (`policy_f64`)": lambda tmp: _c(tmp, "f64"),
    "ONNX float32": lambda tmp: _onnx(tmp, ExportOptions(), "float32"),
    "C float32 (`policy_f32`)": lambda tmp: _c(tmp, "f32"),
    "the policy as evaluated (float32 boundary) against the float64 path":
        lambda tmp: _halves(boundary_gap(POLICY, observations_for(POLICY, ExportOptions()),
                                         ExportOptions())),
}
"""How each row of the docs' table is measured."""


def test_the_docs_table_has_a_measurement_for_every_row():
    assert set(stated_figures()) == set(MEASURE)


@pytest.mark.parametrize("path", list(MEASURE))
def test_the_docs_state_the_measured_figure(path, tmp_path):
    stated_in, stated_out, tolerance = stated_figures()[path]
    measured = MEASURE[path](tmp_path)
    for stated, got in zip((stated_in, stated_out), measured, strict=True):
        a, b = max(stated, FLOOR), max(got, FLOOR)
        assert b / 10 <= a <= b * 10, (f"{path}: docs/guide/export.md states {stated:.2g}, "
                                       f"measured {got:.2g}")
    tol = {"1e-12": 1e-12, "1e-4": 1e-4}.get(tolerance)
    if tol is not None:                       # the growing float32 rule: tests/test_export_onnx
        assert max(measured) <= tol, (path, measured, tolerance)
    if "float64" in path and "ONNX" in path or path.startswith("C float64"):
        assert tolerance == "1e-12"
