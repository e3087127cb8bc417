"""Equivalence of an exported policy with the numpy forward pass, and its tolerances.

Errors are measured in action units: an output column is divided by its actuator gain
(`spec.actuator_gains`, the larger of its two) when the actuator map is inside, so
1e-12 means the same on a [−1, 1] action as on k_a ∈ [−2500, 5000] N/m. Each precision is
checked against its own reference (`spec.reference_forward`) on the same float64
observations (`spec.sample_observations`):

==========  ==============================  =============================================
precision   reference (`MLPPolicy.act`)     allowed |exported − numpy| [action units]
==========  ==============================  =============================================
float64     ``obs_dtype="float64"``: the    1e-12 everywhere (docs/guide/export.md states
            inputs as given                 the measured figures; tests/test_export_precision.py
                                            measures them)
float32     ``obs_dtype="float32"`` (as     1e-4 · max(1, ‖obs·obs_scale‖∞ / TRAINING_RANGE):
            evaluated): inputs rounded to   1e-4 inside the training range; outside it the
            float32                         float32 rounding of pre-activations grows with
                                            the input
==========  ==============================  =============================================

`boundary_gap` is the third figure: how far the policy as evaluated (float32 boundary) is
from the float64 path on float64 inputs: not an export error, the cost of the rounding.

`check_bundle` checks an export folder's files against their manifest (each file's
bytes and sha256): the reader's half of the manifest-last protocol of `bundle`.
"""

from __future__ import annotations

import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..common.fileset import recover
from ..common.validation import InputError
from ..controllers.policy import MLPPolicy
from .spec import (
    TRAINING_RANGE,
    ExportOptions,
    actuator_gains,
    journal_tag,
    reference_forward,
    sample_observations,
)

TOLERANCE = {"float64": 1e-12, "float32": 1e-4}
"""Base tolerance per precision [action units]."""
N_OBSERVATIONS = 10_000
"""Observations per verification (half inside, half outside the training range)."""
SEED = 0
"""`numpy.random.default_rng` seed of the verification observations."""


def observations_for(policy: MLPPolicy, options: ExportOptions, n: int = N_OBSERVATIONS,
                     seed: int = SEED) -> np.ndarray:
    """The verification observations in the units the export takes (raw or normalised)."""
    return sample_observations(policy, n, np.random.default_rng(seed),
                               normalised=not options.normalise)


def errors(out: np.ndarray, ref: np.ndarray, options: ExportOptions) -> np.ndarray:
    """Per-observation max |out − ref| in action units, shape (n,)."""
    scale = np.ones(2)
    if options.actuator_map:
        pos, neg = actuator_gains(options.params)
        scale = np.maximum(np.abs(pos), np.abs(neg))
    return np.max(np.abs(np.asarray(out) - ref) / scale, axis=1)


def allowed(policy: MLPPolicy, obs: np.ndarray, options: ExportOptions,
            precision: str) -> np.ndarray:
    """Per-observation tolerance [action units], shape (n,) (see the module table)."""
    base = TOLERANCE[precision]
    if precision == "float64":
        return np.full(len(obs), base)
    x = np.asarray(obs, dtype=np.float64)
    if options.normalise and policy.obs_scale is not None:
        x = x * policy.obs_scale
    return base * np.maximum(1.0, np.max(np.abs(x), axis=1) / TRAINING_RANGE)


REFERENCE = {"float64": "MLPPolicy.act with obs_dtype float64 (inputs as given)",
             "float32": "MLPPolicy.act with obs_dtype float32 (inputs rounded to float32, as "
                        "evaluated)"}
"""What each precision is compared with (the manifest's ``reference``)."""


def summary(policy: MLPPolicy, obs: np.ndarray, out: np.ndarray, options: ExportOptions,
            precision: str) -> dict:
    """Max error inside / outside the training range against the precision's reference,
    the tolerance and whether it holds."""
    ref = reference_forward(policy, obs, options, precision)
    err = errors(out, ref, options)
    tol = allowed(policy, obs, options, precision)
    half = len(obs) // 2                        # sample_observations: inside first
    return {"precision": precision, "observations": len(obs),
            "reference": REFERENCE[precision],
            "max_abs_error": float(err.max()), "max_abs_error_inside": float(err[:half].max()),
            "max_abs_error_outside": float(err[half:].max()),
            "tolerance": TOLERANCE[precision],
            "tolerance_rule": "1e-12" if precision == "float64" else
            "1e-4 · max(1, ‖obs·obs_scale‖∞ / 6)",
            "passed": bool(np.all(err <= tol))}


def boundary_gap(policy: MLPPolicy, obs: np.ndarray, options: ExportOptions) -> np.ndarray:
    """Per-observation max |policy as evaluated − float64 path| [action units], shape (n,):
    the float32 boundary's rounding of float64 inputs (`reference_forward` of both)."""
    return errors(reference_forward(policy, obs, options, "float32"),
                  reference_forward(policy, obs, options, "float64"), options)


def verify_onnx(policy: MLPPolicy, paths: dict, options: ExportOptions, dtype: str) -> dict:
    """Run both ONNX files in onnxruntime on the verification observations."""
    from .onnx_export import run_onnx

    obs = observations_for(policy, options)
    res = {"runtime": "onnxruntime", "seed": SEED}
    for key, path in paths.items():
        res[key] = summary(policy, obs, run_onnx(path, obs), options, dtype)
    res["passed"] = all(res[k]["passed"] for k in paths)
    return res


def verify_c(policy: MLPPolicy, directory, name: str, options: ExportOptions) -> dict:
    """Compile the C export with the system compiler and compare both variants."""
    import tempfile
    from pathlib import Path

    from .c_export import CFLAGS, EVAL_HARNESS, compile_harness, find_compiler, run_harness

    cc = find_compiler()
    if cc is None:
        return {"skipped": "no C compiler found (CC, cc, gcc, clang)"}
    obs = observations_for(policy, options)
    with tempfile.TemporaryDirectory() as tmp:
        import shutil

        for suffix in (".h", ".c"):
            shutil.copy(Path(directory) / f"{name}{suffix}", tmp)
        exe = compile_harness(tmp, name, EVAL_HARNESS, "verify_harness")
        f64, f32 = run_harness(exe, obs)
    res = {"compiler": cc, "cflags": list(CFLAGS), "seed": SEED,
           "f64": summary(policy, obs, f64, options, "float64"),
           "f32": summary(policy, obs, f32, options, "float32")}
    res["passed"] = res["f64"]["passed"] and res["f32"]["passed"]
    return res


@dataclass(frozen=True)
class Bundle:
    """A bundle that `check_bundle` found whole."""

    manifest: dict
    """Its manifest."""
    files: dict[str, Path]
    """role → path of each file, the manifest included."""
    recovered: str | None
    """What was done first about a replacement a kill interrupted (None: nothing)."""


def check_bundle(directory: str | Path, name: str = "policy", repair: bool = True) -> Bundle:
    """The bundle `name` in `directory`, if every file its manifest lists is there, a
    regular file with the listed bytes and sha256.

    With `repair`, a replacement of the bundle that a kill interrupted is finished first
    (`common.fileset.recover`: the old bundle or the new one stands, never a mix).

    Raises
    ------
    FileNotFoundError
        Without a manifest.
    InputError
        For a damaged manifest, a missing file or one that does not match (the message
        names the file and what differs).
    """
    from . import manifest as _manifest

    directory = Path(directory)
    note = recover(directory, journal_tag(name)) if repair else None
    index = directory / _manifest.file_name(name)
    doc = _manifest.read(index)
    files = {}
    for entry in doc["files"]:
        path = directory / entry["path"]
        try:
            st = path.lstat()
        except FileNotFoundError:
            raise InputError(f"{path}: missing; the manifest {index.name} lists it") from None
        if not stat.S_ISREG(st.st_mode):
            raise InputError(f"{path}: not a regular file; the manifest {index.name} lists one")
        if st.st_size != entry["bytes"] or _manifest.sha256(path) != entry["sha256"]:
            raise InputError(f"{path}: {st.st_size} bytes, sha256 {_manifest.sha256(path)[:12]}"
                             f"…; the manifest {index.name} lists {entry['bytes']} bytes, "
                             f"sha256 {entry['sha256'][:12]}… (the bundle is not whole)")
        files[entry.get("role") or entry["path"]] = path
    files["manifest"] = index
    return Bundle(doc, files, note)
