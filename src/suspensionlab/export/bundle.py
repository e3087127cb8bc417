"""One export: the target files, the verification against numpy, the manifest beside them.

An export into a folder that holds a bundle of the same name replaces that bundle as a
whole (`common.fileset`): the new files are written and verified in a staging folder
beside the old ones, and moved in with the manifest last, so that after an error or a
kill at any moment the folder holds the old bundle or the new one, each file matching
its manifest's sha256 (`verify.check_bundle` finishes a replacement a kill interrupted;
so does the next export). Files of the old bundle that the new one lacks (another
format under the same name) are removed while they still match the old manifest;
anything else in the folder is left alone.

Why a journal and not a swap of the folder: the folder is the user's (``--out .``, a
folder with other bundles and files); only the bundle's own files are the tool's to
replace, and only renames inside the folder are atomic on every file system.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..common.files import check_output_folder
from ..common.fileset import replace_set
from ..common.validation import InputError, require
from ..controllers.policy import MLPPolicy, load_policy
from . import manifest
from .spec import DEFAULT_OPTIONS, ExportOptions, check_name, check_policy, journal_tag

FORMATS = ("onnx", "c")


@dataclass(frozen=True)
class ExportResult:
    """What an export wrote."""

    files: dict[str, Path]
    """role → path of every file written (manifest included)."""
    manifest: dict
    """The manifest document."""
    recovered: str | None = None
    """What was done first about an export into the folder that a kill interrupted."""

    @property
    def passed(self) -> bool:
        """True unless a verification ran and failed."""
        v = self.manifest.get("verification") or {}
        return v.get("passed", True) is not False


def load_exportable(spec: str) -> MLPPolicy:
    """A learned policy by --controller argument (pretrained, .safetensors, authors' .pt)."""
    from ..controllers.registry import CLASSIC_NAMES

    if str(spec).lower() in CLASSIC_NAMES:
        raise InputError(f"--controller = {spec!r}: a classic law, not a learned policy; must be "
                         "pretrained, a .safetensors policy file or the authors' actor .pt")
    return check_policy(load_policy(spec))


def export_policy(spec: str, fmt: str, directory: str | Path, name: str = "policy",
                  options: ExportOptions = DEFAULT_OPTIONS, dtype: str = "float64",
                  verify: bool = True, command: str = "") -> ExportResult:
    """Export the policy `spec` names to `directory` as ``fmt`` ("onnx" or "c").

    ONNX writes NAME.onnx (dynamic batch) and NAME_b1.onnx (batch 1) in `dtype`; C
    writes NAME.h and NAME.c (float64 and float32 functions). With `verify`, the
    outputs on `verify.N_OBSERVATIONS` observations are compared with numpy (ONNX with
    onnxruntime; C compiled with the system compiler, skipped if there is none) and
    the errors go into NAME_manifest.json. A bundle of the same name already in
    `directory` is replaced as a whole (module docstring): after an error, the old one.
    """
    require(fmt in FORMATS, "--format", fmt, " or ".join(FORMATS))
    check_name(name)
    check_output_folder(directory, "--out")
    policy = load_exportable(spec)
    directory = Path(directory)
    doc = f"suspensionlab policy {policy.name!r} exported by: {command or 'export_policy'}"
    index = manifest.file_name(name)
    old = manifest.unchanged_files(directory / index)
    with replace_set(directory, journal_tag(name)) as staging:
        stage = staging.path
        files, target, verification = _write(policy, fmt, stage, name, options, dtype, doc,
                                             verify)
        doc_json = manifest.build(policy, spec, options, target, files, stage, command,
                                  verification)
        manifest.write(doc_json, stage / index)
        staging.commit([p.name for p in files.values()] + [index], remove=old)
    final = {role: directory / p.name for role, p in files.items()}
    final["manifest"] = directory / index
    return ExportResult(final, doc_json, staging.recovered)


def _write(policy: MLPPolicy, fmt: str, directory: Path, name: str, options: ExportOptions,
           dtype: str, doc: str, verify: bool) -> tuple[dict[str, Path], dict, dict | None]:
    """Write the target files into `directory` and verify them: (files, target, verification)."""
    verification = None
    if fmt == "onnx":
        from .onnx_export import IR_VERSION, OPSET, export_onnx

        paths = export_onnx(policy, directory, name, options, dtype, doc)
        files = {"onnx_dynamic_batch": paths["dynamic"], "onnx_batch1": paths["batch1"]}
        target = {"format": "onnx", "opset": OPSET, "ir_version": IR_VERSION, "dtype": dtype,
                  "input": "obs", "output": "actuator" if options.actuator_map else "action",
                  "shapes": {paths["dynamic"].name: "(batch, n_obs) → (batch, 2)",
                             paths["batch1"].name: "(1, n_obs) → (1, 2)"}}
        if verify:
            from .verify import verify_onnx

            verification = verify_onnx(policy, paths, options, dtype)
        return files, target, verification
    from .c_export import CFLAGS, export_c

    paths = export_c(policy, directory, name, options, comment=doc)
    files = {"c_header": paths["header"], "c_source": paths["source"]}
    target = {"format": "c", "standard": "C99", "tested_cflags": list(CFLAGS),
              "functions": [f"void {name}_f64(const double obs[N_OBS], double out[2])",
                            f"void {name}_f32(const float obs[N_OBS], float out[2])"],
              "libm": sorted({"tanh", "tanhf"} if "tanh" in
                             (policy.activation, policy.output_activation) else set()),
              "allocation": "none (fixed-size arrays on the stack)"}
    if verify:
        from .verify import verify_c

        verification = verify_c(policy, directory, name, options)
    return files, target, verification
