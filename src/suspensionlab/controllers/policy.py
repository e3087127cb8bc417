"""Learned policies as numpy controllers: an MLP forward pass, no torch needed.

Two file formats load here:

- this project's policy file, a safetensors file with tensors ``layers.{i}.weight``
  (out, in) and ``layers.{i}.bias`` (out,) and string metadata
  ``{"format": "suspensionlab-mlp-policy", "observation": ..., "activation":
  "relu", "output_activation": "tanh", "obs_scale": JSON list or absent, "vehicle":
  "quarter" | "half" | "full" (absent: quarter)}``;
- the seed's authors' actor (RL4Suspension-ICMLA23) as a PyTorch state_dict
  (keys hidden1.weight … output.bias; 6→16→16→2, ReLU, tanh; output 0 →
  damping, output 1 → stiffness), loaded with ``weights_only=True``. This one
  needs torch to read the file, and only to read it.
"""

from __future__ import annotations

import errno
import io
import json
import math
import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..common.files import atomic_write_bytes
from ..common.reading import read_regular_file
from ..common.validation import InputError
from ..rollout import observations
from .names import PRETRAINED_NAME, PRETRAINED_PREVIEW_NAME, SHIPPED_NAMES  # noqa: F401  (public)

FORMAT = "suspensionlab-mlp-policy"
PRETRAINED_DIR = Path(__file__).resolve().parent.parent / "data" / "pretrained"
"""The shipped policies, ``<name>.safetensors`` for each of `names.SHIPPED_NAMES`."""
AUTHORS_KEYS = ("hidden1.weight", "hidden1.bias", "hidden2.weight", "hidden2.bias",
                "output.weight", "output.bias")

_ACTIVATIONS = {
    "relu": lambda x: np.maximum(x, 0.0),
    "tanh": np.tanh,
    "identity": lambda x: x,
}


class MLPPolicy:
    """A deterministic MLP policy: obs → hidden (activation) … → output_activation → action.

    Parameters
    ----------
    weights, biases : sequences of ndarray
        Layer i maps x ↦ W_i x + b_i, W_i of shape (out, in) (PyTorch's layout).
    observation : str
        Observation set the policy reads (`suspensionlab.rollout.observations`).
    obs_scale : ndarray, optional
        Observations are multiplied by this (per component) before the first layer.
    vehicle : str
        The vehicle it drives ("quarter", "half", "full"): sets the input size (the
        observation set on that vehicle) and the output size (its action size).
    obs_dtype : {"float32", "float64"}
        The network boundary. "float32" (the default): observations are rounded to float32
        first, as the policy was trained (its weights are float32 values) and as `evaluate`
        runs it. "float64": observations are taken as given, float64 end to end: what the
        float64 ONNX graph and the C ``_f64`` function compute (`export.verify`: they agree
        to 1e-12 on float64 inputs). The network itself computes in float64 in both.
    """

    OBS_DTYPES = ("float32", "float64")
    """What `obs_dtype` takes."""

    def __init__(self, weights: Sequence[np.ndarray], biases: Sequence[np.ndarray],
                 observation: str = "paper", activation: str = "relu",
                 output_activation: str = "tanh", obs_scale: np.ndarray | None = None,
                 name: str = "policy", vehicle: str = "quarter",
                 obs_dtype: str = "float32") -> None:
        if len(weights) != len(biases) or not weights:
            raise InputError(f"policy {name!r}: need as many biases as weight matrices (>= 1)")
        self.weights = [np.asarray(w, dtype=np.float64) for w in weights]
        self.biases = [np.asarray(b, dtype=np.float64) for b in biases]
        from ..vehicle.registry import make_vehicle

        model = make_vehicle(vehicle)
        self.vehicle = model.name
        d_obs = observations.dimension(observation, model.n_states, model.n_corners)
        d_in = d_obs
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            if w.ndim != 2 or w.shape[1] != d_in or b.shape != (w.shape[0],):
                raise InputError(f"policy {name!r}: layer {i} has weight {w.shape} and bias "
                                 f"{b.shape}; expected ({'k'}, {d_in}) and (k,)")
            d_in = w.shape[0]
        if d_in != model.n_actuators:
            raise InputError(f"policy {name!r}: output size {d_in}: must be "
                             f"{model.n_actuators} ((damping, stiffness) per corner of the "
                             f"{model.name} car)")
        for act in (activation, output_activation):
            if act not in _ACTIVATIONS:
                raise InputError(f"policy {name!r}: activation {act!r}: must be one of "
                                 f"{', '.join(_ACTIVATIONS)}")
        self.observation = observation
        self.activation = activation
        self.output_activation = output_activation
        self.obs_scale = None if obs_scale is None else np.asarray(obs_scale, dtype=np.float64)
        if self.obs_scale is not None and self.obs_scale.shape != (d_obs,):
            raise InputError(f"policy {name!r}: obs_scale shape {self.obs_scale.shape}: "
                             f"must be ({d_obs},)")
        if obs_dtype not in self.OBS_DTYPES:
            raise InputError(f"policy {name!r}: obs_dtype {obs_dtype!r}: must be "
                             f"{' or '.join(self.OBS_DTYPES)}")
        self.obs_dtype = obs_dtype
        self.name = name

    def replace(self, **changes) -> MLPPolicy:
        """A copy with some constructor arguments changed (``obs_dtype="float64"``,
        ``obs_scale=None``, ...)."""
        args = {"weights": self.weights, "biases": self.biases,
                "observation": self.observation, "activation": self.activation,
                "output_activation": self.output_activation, "obs_scale": self.obs_scale,
                "name": self.name, "vehicle": self.vehicle, "obs_dtype": self.obs_dtype}
        return MLPPolicy(**{**args, **changes})

    stateless = True
    """No memory between steps, no coupling between cars (`rollout.protocols`)."""

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions (n, n_actuators) in [−1, 1] for observations (n, d_obs), in float64;
        the observations rounded to float32 first unless ``obs_dtype`` is "float64"."""
        x = np.asarray(obs, dtype=np.float32 if self.obs_dtype == "float32" else np.float64)
        x = x.astype(np.float64)
        if self.obs_scale is not None:
            x = x * self.obs_scale
        hidden = _ACTIVATIONS[self.activation]
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = x @ w.T + b
            x = _ACTIVATIONS[self.output_activation](x) if i == last else hidden(x)
        return x

    def save(self, path: str | Path, extra_metadata: dict[str, str] | None = None) -> Path:
        """Write this policy as a safetensors policy file, atomically."""
        return atomic_write_bytes(path, self.to_bytes(extra_metadata))

    def to_bytes(self, extra_metadata: dict[str, str] | None = None) -> bytes:
        """This policy as the bytes of a safetensors policy file (what `save` writes), for a
        writer that replaces it together with other files.

        The same policy and metadata give the same bytes (the header's keys sorted), so a
        file's sha256 names its content: a summary or JSON that records it can be checked
        against the file."""
        from safetensors.numpy import save

        tensors = {}
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            tensors[f"layers.{i}.weight"] = np.ascontiguousarray(w, dtype=np.float32)
            tensors[f"layers.{i}.bias"] = np.ascontiguousarray(b, dtype=np.float32)
        meta = {"format": FORMAT, "observation": self.observation,
                "activation": self.activation, "output_activation": self.output_activation,
                "vehicle": self.vehicle}
        if self.obs_scale is not None:
            meta["obs_scale"] = json.dumps(self.obs_scale.tolist())
        meta.update(extra_metadata or {})
        return _sorted_header(save(tensors, metadata=meta))


def _sorted_header(data: bytes) -> bytes:
    """Safetensors bytes with the JSON header's keys sorted (the writer orders the metadata
    by a hash, which differs from one process to the next), padded with spaces to 8 bytes
    as the format asks; the tensor bytes and their offsets are unchanged."""
    n = int.from_bytes(data[:8], "little")
    header = json.dumps(json.loads(data[8:8 + n]), sort_keys=True, separators=(",", ":"))
    raw = header.encode("utf-8")
    raw += b" " * (-len(raw) % 8)
    return len(raw).to_bytes(8, "little") + raw + data[8 + n:]


def _check_arrays(path: Path, arrays: dict[str, object]) -> dict[str, np.ndarray]:
    """Every tensor of a policy file as float64: numeric and finite, else `InputError`."""
    out = {}
    for key, value in arrays.items():
        if hasattr(value, "detach"):                    # a torch tensor
            value = value.detach().cpu().numpy()
        try:
            arr = np.asarray(value)
            ok = arr.dtype.kind in "fiu" and arr.size > 0
            arr = arr.astype(np.float64) if ok else arr
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise InputError(f"{path}: tensor {key!r} is not a non-empty numeric array "
                             f"(got {type(value).__name__})")
        if not np.isfinite(arr).all():
            raise InputError(f"{path}: tensor {key!r} holds {int((~np.isfinite(arr)).sum())} "
                             "NaN or infinite values; a policy's weights must be finite")
        out[key] = arr
    return out


def _obs_scale(path: Path, text: str) -> list[float]:
    try:
        scale = json.loads(text)
    except ValueError:
        scale = None
    ok = isinstance(scale, list) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0
        for v in scale)
    if not ok:
        shown = text if len(text) <= 60 else text[:57] + "..."
        raise InputError(f"{path}: metadata obs_scale = {shown!r}: must be a JSON list of "
                         "finite numbers > 0")
    return scale


def load_policy_file(path: str | Path, name: str | None = None) -> MLPPolicy:
    """Load this project's safetensors policy file; any defect is an `InputError` naming it."""
    path = Path(path)
    return policy_from_bytes(_read_policy(path, "a .safetensors policy file"), path, name)


def policy_from_bytes(data: bytes, path: str | Path, name: str | None = None) -> MLPPolicy:
    """The policy in the bytes of a policy file (`load_policy_file` once read; a writer's
    bytes before they are written); `path` names it in messages (and by its stem)."""
    from safetensors import SafetensorError
    from safetensors.numpy import load

    path = Path(path)
    try:
        meta = _safetensors_metadata(data)
        tensors = load(data)
    except (SafetensorError, OSError, ValueError, TypeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a readable safetensors policy file ({exc})") from exc
    if meta.get("format") != FORMAT:
        raise InputError(f"{path}: metadata format = {meta.get('format')!r}: must be {FORMAT!r}")
    tensors = _check_arrays(path, tensors)
    n = len([k for k in tensors if k.endswith(".weight")])
    try:
        weights = [tensors[f"layers.{i}.weight"] for i in range(n)]
        biases = [tensors[f"layers.{i}.bias"] for i in range(n)]
    except KeyError as exc:
        raise InputError(f"{path}: missing tensor {exc.args[0]} (keys: {sorted(tensors)})") from exc
    scale = _obs_scale(path, meta["obs_scale"]) if "obs_scale" in meta else None
    try:
        return MLPPolicy(weights, biases, observation=meta.get("observation", "paper"),
                         activation=meta.get("activation", "relu"),
                         output_activation=meta.get("output_activation", "tanh"),
                         obs_scale=scale, name=name or path.stem,
                         vehicle=meta.get("vehicle", "quarter"))
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


MAX_POLICY_BYTES = 256 * 2**20
"""Largest policy file read [B] (the shipped ones are a few KiB)."""


def _read_policy(path: Path, what: str) -> bytes:
    """The bytes of a policy file (`common.reading`: a regular file of at most
    `MAX_POLICY_BYTES`; a folder or a pipe is one line saying what it is)."""
    try:
        return read_regular_file(path, what, MAX_POLICY_BYTES)
    except FileNotFoundError:
        raise FileNotFoundError(errno.ENOENT, "policy file not found", str(path)) from None


def _safetensors_metadata(data: bytes) -> dict:
    """The ``__metadata__`` of a safetensors file's bytes (an 8-byte little-endian header
    length, then the JSON header)."""
    if len(data) < 8:
        raise ValueError(f"{len(data)} bytes, shorter than the 8-byte header length")
    n = int.from_bytes(data[:8], "little")
    if n > len(data) - 8:
        raise ValueError(f"header of {n} bytes in a file of {len(data)}")
    header = json.loads(data[8:8 + n].decode("utf-8"))
    meta = header.get("__metadata__") if isinstance(header, dict) else None
    if meta is not None and not (isinstance(meta, dict)
                                 and all(isinstance(v, str) for v in meta.values())):
        raise ValueError("__metadata__ is not an object of strings")
    return meta or {}


def policy_from_authors_state_dict(state: dict, name: str = "authors") -> MLPPolicy:
    """The authors' actor from its state_dict (arrays or tensors, keys hidden1.weight …)."""
    missing = [k for k in AUTHORS_KEYS if k not in state]
    extra = sorted(set(state) - set(AUTHORS_KEYS), key=str)
    if missing or extra:
        raise InputError(f"authors' actor state_dict: missing keys {missing}, unexpected keys "
                         f"{extra}; expected exactly {list(AUTHORS_KEYS)}")
    arr = _check_arrays(Path(f"authors' actor {name!r}"), {k: state[k] for k in AUTHORS_KEYS})
    return MLPPolicy([arr["hidden1.weight"], arr["hidden2.weight"], arr["output.weight"]],
                     [arr["hidden1.bias"], arr["hidden2.bias"], arr["output.bias"]],
                     observation="paper", name=name)


AUTHORS_ACTOR_ENV = "SUSPENSIONLAB_AUTHORS_ACTOR"
"""Environment variable naming the authors' actor file (`authors_actor_path`)."""


def authors_actor_path() -> Path:
    """Where the authors' published actor (as a state_dict) is looked for: the file named by
    ``$SUSPENSIONLAB_AUTHORS_ACTOR``, else ``shared/reference/`` beside a source checkout
    (the one place tests and benchmarks resolve it). It may not exist."""
    env = os.environ.get(AUTHORS_ACTOR_ENV)
    if env:
        return Path(env)
    checkout = Path(__file__).resolve().parents[3]          # src/suspensionlab/controllers
    return checkout.parent / "shared" / "reference" / "rl4suspension_actor_state_dict.pt"


def load_authors_actor(path: str | Path) -> MLPPolicy:
    """Load the authors' actor from a PyTorch state_dict file (``weights_only=True``)."""
    path = Path(path)
    data = _read_policy(path, "a PyTorch state_dict file (.pt)")
    import pickle

    import torch  # only to read the authors' file format

    try:
        with warnings.catch_warnings():         # torch warns about pickle protocols: noise
            warnings.simplefilter("ignore")
            state = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for bad files
        text = str(exc)
        if isinstance(exc, pickle.UnpicklingError) and "WeightsUnpickler error:" in text:
            detail = text.split("WeightsUnpickler error:", 1)[1].strip().split("\n\n")[0]
            raise InputError(f"{path}: not a readable PyTorch state_dict of tensors ("
                             f"{' '.join(detail.split())}); nothing in it was run") from None
        first = str(exc).splitlines()[0].split(". ")[0] if str(exc).strip() else ""
        raise InputError(f"{path}: not a readable PyTorch state_dict ({type(exc).__name__}"
                         f"{': ' + first if first else ''})") from None
    if not isinstance(state, dict):
        raise InputError(f"{path}: holds a {type(state).__name__}, not a state_dict; save one "
                         "with torch.save(module.state_dict(), path)")
    _check_arrays(path, {k: v for k, v in state.items() if k in AUTHORS_KEYS})
    try:
        return policy_from_authors_state_dict(state, name=path.stem)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def load_policy(spec: str | Path) -> MLPPolicy:
    """Load a policy by name or path: "pretrained", "pretrained-preview", a .safetensors file,
    or the authors' .pt."""
    if str(spec) in SHIPPED_NAMES:
        path = PRETRAINED_DIR / f"{spec}.safetensors"
        if not path.is_file():
            raise FileNotFoundError(f"no {spec} policy is shipped yet ({path})")
        return load_policy_file(path, name=str(spec))
    path = Path(spec)
    if path.suffix.lower() in (".pt", ".pth"):
        return load_authors_actor(path)
    return load_policy_file(path)
