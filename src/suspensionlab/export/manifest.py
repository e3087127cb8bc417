"""The manifest written beside every export: ``NAME_manifest.json``.

===========================  ====================================================================
key                          meaning
===========================  ====================================================================
``format``                   ``"suspensionlab-export"``; ``format_version`` 1
``suspensionlab_version``    version that wrote the export
``command``                  the export command as run
``created_utc``              ISO 8601 time of the export
``source``                   ``policy`` (the --controller argument), ``path``, ``sha256`` of the
                             policy file, ``provenance`` (its sidecar JSON's command, preset,
                             seed, date, when there is one)
``network``                  layer sizes, activations, observation set, obs_scale
``options``                  ``normalisation_inside``, ``actuator_map_inside``, actuator bounds
``observation``              one row per input: index, name, meaning, unit, obs_scale
``output``                   one row per output: index, name, meaning, unit
``target``                   ``onnx`` (opset, IR version, dtype, input/output names, files) or
                             ``c`` (functions, C standard, libm calls)
``files``                    every file written: path (relative), role, bytes, sha256
``verification``             max error against numpy on the verification set, or why skipped
===========================  ====================================================================

`read` reads a manifest back through `common.reading` and checks the keys a reader
relies on (format, version, and each file's path, bytes and sha256), naming the file
and the field when one is wrong.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
from pathlib import Path

from .._version import __version__
from ..common.files import atomic_write_bytes
from ..common.reading import open_regular_file, read_json
from ..common.validation import InputError
from ..controllers.policy import PRETRAINED_DIR, SHIPPED_NAMES, MLPPolicy
from .spec import ExportOptions, effective_scale, observation_table, output_table

FORMAT = "suspensionlab-export"
FORMAT_VERSION = 1
_PROVENANCE_KEYS = ("name", "command", "preset", "seed", "date", "episodes", "env_steps")


def file_name(name: str) -> str:
    """The manifest's file name of bundle `name`: ``NAME_manifest.json``."""
    return f"{name}_manifest.json"


def sha256(path: str | Path) -> str:
    """Hex SHA-256 of a regular file's bytes (`common.reading`: a pipe is refused, never
    waited on)."""
    h = hashlib.sha256()
    with open_regular_file(path, "a file to hash", 2**62) as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def policy_path(spec: str) -> Path:
    """The file a --controller argument names ("pretrained", "pretrained-preview" → the shipped
    safetensors)."""
    if spec in SHIPPED_NAMES:
        return PRETRAINED_DIR / f"{spec}.safetensors"
    return Path(spec)


def source_entry(spec: str) -> dict:
    """``source``: the argument, the file, its SHA-256 and its sidecar JSON's provenance."""
    path = policy_path(spec)
    entry = {"policy": spec, "path": str(path), "sha256": sha256(path), "provenance": None}
    side = path.with_suffix(".json")
    if side.is_file():
        try:
            meta = read_json(side, "a policy's provenance JSON")
        except (OSError, ValueError):           # InputError is a ValueError
            meta = None
        if isinstance(meta, dict):
            entry["provenance"] = {k: meta[k] for k in _PROVENANCE_KEYS if k in meta}
            entry["provenance"]["file"] = str(side)
    return entry


def build(policy: MLPPolicy, spec: str, options: ExportOptions, target: dict,
          files: dict[str, Path], directory: Path, command: str,
          verification: dict | None) -> dict:
    """The manifest as a JSON-ready dict."""
    scale = effective_scale(policy, options)
    p = options.params
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "suspensionlab_version": __version__,
        "command": command,
        "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "source": source_entry(spec),
        "network": {
            "layers": [list(w.shape[::-1]) for w in policy.weights],
            "layers_doc": "[inputs, outputs] per layer; y = act(W x + b), W stored (out, in)",
            "activation": policy.activation,
            "output_activation": policy.output_activation,
            "observation": policy.observation,
            "obs_scale": None if policy.obs_scale is None else policy.obs_scale.tolist(),
        },
        "options": {
            "normalisation_inside": scale is not None,
            "normalisation_doc": ("the input is SI; the export multiplies by obs_scale"
                                  if scale is not None else
                                  "multiply SI observations by obs_scale before calling"
                                  if policy.obs_scale is not None else "no normalisation"),
            "actuator_map_inside": options.actuator_map,
            "actuator_bounds": {"c_a_min": p.c_a_min, "c_a_max": p.c_a_max,
                                "k_a_min": p.k_a_min, "k_a_max": p.k_a_max},
        },
        "observation": observation_table(policy),
        "output": output_table(options),
        "target": target,
        "files": [{"path": str(path.relative_to(directory)), "role": role,
                   "bytes": path.stat().st_size, "sha256": sha256(path)}
                  for role, path in files.items()],
        "verification": verification,
    }


def write(doc: dict, path: str | Path) -> Path:
    """Write the manifest atomically."""
    text = json.dumps(doc, indent=2, ensure_ascii=False, allow_nan=False) + "\n"
    return atomic_write_bytes(path, text.encode("utf-8"))


def _is_hex64(value: object) -> bool:
    return isinstance(value, str) and len(value) == 64 and all(c in "0123456789abcdef"
                                                               for c in value)


def read(path: str | Path) -> dict:
    """A manifest, read back and checked; `InputError` naming the file and the field."""
    path = Path(path)
    doc = read_json(path, "an export manifest (JSON)")
    if not isinstance(doc, dict):
        raise InputError(f"{path}: a JSON {type(doc).__name__}; must be an export manifest "
                         "(an object)")
    if doc.get("format") != FORMAT:
        raise InputError(f"{path}: format = {doc.get('format')!r}: must be {FORMAT!r}")
    if doc.get("format_version") != FORMAT_VERSION:
        raise InputError(f"{path}: format_version = {doc.get('format_version')!r}: this "
                         f"suspensionlab reads {FORMAT_VERSION}")
    files = doc.get("files")
    if not (isinstance(files, list) and files):
        raise InputError(f"{path}: files = {files!r}: must be a non-empty list")
    for i, entry in enumerate(files):
        ok = (isinstance(entry, dict) and isinstance(entry.get("path"), str)
              and entry["path"] not in ("", ".", "..") and "/" not in entry["path"]
              and "\\" not in entry["path"]
              and isinstance(entry.get("bytes"), int) and not isinstance(entry["bytes"], bool)
              and entry["bytes"] >= 0 and _is_hex64(entry.get("sha256")))
        if not ok:
            raise InputError(f"{path}: files[{i}] = {entry!r}: must be {{path: a file name in "
                             "the folder, role, bytes: an integer >= 0, sha256: 64 hex "
                             "digits}")
    return doc


def unchanged_files(path: str | Path) -> list[str]:
    """The files of the bundle whose manifest is `path` that still match it (bytes and
    sha256): the ones a new export under that name may remove. Empty if the manifest is
    missing or damaged (then nothing is removed)."""
    path = Path(path)
    try:
        doc = read(path)
    except (OSError, InputError):
        return []
    out = []
    for entry in doc["files"]:
        f = path.parent / entry["path"]
        try:
            if (f.is_file() and not f.is_symlink() and f.stat().st_size == entry["bytes"]
                    and sha256(f) == entry["sha256"]):
                out.append(entry["path"])
        except OSError:
            continue
    return out
