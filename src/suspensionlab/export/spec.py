"""What an exported policy computes, written once for every exporter and its tests.

An exported policy is the numpy `MLPPolicy` forward pass, optionally with the
observation normalisation (``obs · obs_scale`` before the first layer) and the
action-to-actuator map (`vehicle.params.action_to_actuator`) folded in:

====================  ==============================================================
stage                 computation
====================  ==============================================================
normalisation (opt.)  x = obs · obs_scale  (per component; skipped if the policy has none)
layer i               x = act_i(W_i x + b_i), act_i the hidden activation (relu), the last
                      layer's the output activation (tanh)
actuator map (opt.)   a = clip(x, −1, 1); out_j = a_j·pos_j if a_j > 0 else a_j·neg_j with
                      pos = (c_a_max, k_a_max), neg = (−c_a_min, −k_a_min)
                      (Table I: c_a = 600·a0 [N·s/m], k_a = 5000·a1 or 2500·a1 [N/m])
====================  ==============================================================

Outputs keep the action's column order: column 0 is damping (a0 or c_a), column 1
stiffness (a1 or k_a). `reference_forward` is the numpy truth the ONNX graph and the
C code are checked against, one per precision of the export:

=========  ==============================================================================
precision  reference (`MLPPolicy.act`)
=========  ==============================================================================
float64    ``obs_dtype="float64"``: the observations as given, float64 end to end (the
           float64 ONNX graph, the C ``_f64`` function)
float32    ``obs_dtype="float32"``, the policy as trained and as `evaluate` runs it: the
           observations rounded to float32, the network in float64 (the float32 ONNX graph
           and the C ``_f32`` function take float32 inputs and compute in float32)
=========  ==============================================================================

The verification observations (`sample_observations`) are float64, not float32-
representable, so that the float64 paths are checked on inputs float32 cannot hold.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..common.validation import InputError, require
from ..controllers.policy import MLPPolicy
from ..rollout import observations
from ..vehicle.params import PAPER, QuarterCarParams, action_to_actuator

TRAINING_RANGE = 6.0
"""Half-width of the "inside the training range" box in normalised units (obs·obs_scale).

The shipped policy on the paper protocol (K = 5 per scenario) sees at most 4.0 (ẋ_b), 5.5
(ẋ_w) and 3.8 (ẋ_r) in these units, i.e. 0.40, 1.37 and 1.27 m/s."""
OUTSIDE_FACTOR = 10.0
"""Observations "outside the training range" reach this many times `TRAINING_RANGE`."""
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]{0,62}$")


@dataclass(frozen=True)
class ExportOptions:
    """What is folded into the exported function besides the MLP."""

    normalise: bool = True
    """Multiply observations by the policy's obs_scale inside (input in SI units)."""
    actuator_map: bool = False
    """Map actions to (c_a [N·s/m], k_a [N/m]) inside (output in SI units)."""
    params: QuarterCarParams = PAPER
    """Actuator bounds of the map."""


DEFAULT_OPTIONS = ExportOptions()
"""Normalisation inside, no actuator map, Table I bounds."""


def check_name(name: str) -> str:
    """A name usable as a file stem and a C identifier prefix."""
    require(isinstance(name, str) and bool(_IDENT.fullmatch(name)), "--name", name,
            "a C identifier: a letter or _, then letters, digits or _ (at most 63)")
    return name


def effective_scale(policy: MLPPolicy, options: ExportOptions) -> np.ndarray | None:
    """The obs_scale folded into the export (None if not folded or the policy has none)."""
    return policy.obs_scale if options.normalise and policy.obs_scale is not None else None


def actuator_gains(params: QuarterCarParams) -> tuple[np.ndarray, np.ndarray]:
    """(pos, neg) gains of the actuator map per output column (damping, stiffness)."""
    return (np.array([params.c_a_max, params.k_a_max]),
            np.array([-params.c_a_min, -params.k_a_min]))


PRECISIONS = ("float64", "float32")
"""The exports' arithmetic: float64 (ONNX ``--dtype float64``, C ``_f64``) and float32."""


def reference_forward(policy: MLPPolicy, obs: np.ndarray, options: ExportOptions,
                      precision: str = "float64") -> np.ndarray:
    """What the exported function of `precision` returns for `obs` (n, d_obs): the numpy
    policy with that network boundary (module table), float64, shape (n, 2)."""
    require(precision in PRECISIONS, "precision", precision, " or ".join(PRECISIONS))
    changes = {"obs_dtype": precision}
    if not options.normalise and policy.obs_scale is not None:
        changes["obs_scale"] = None         # the caller normalises: the same network without
    x = policy.replace(**changes).act(np.asarray(obs, dtype=np.float64))
    if options.actuator_map:
        k_a, c_a = action_to_actuator(x, options.params)
        x = np.stack([c_a, k_a], axis=-1)
    return x


def sample_observations(policy: MLPPolicy, n: int, rng: np.random.Generator,
                        normalised: bool = False) -> np.ndarray:
    """n float64 observations, half inside the training range and half outside.

    Inside: uniform in ±`TRAINING_RANGE` normalised units per component; outside:
    uniform in ±`OUTSIDE_FACTOR`·`TRAINING_RANGE` with the component of largest size
    pushed beyond the training box, and 8 rows of extremes (±1e3 and ±500 normalised
    units).
    Raw units (SI) unless `normalised`; float64 values (in general not float32-
    representable: the float32 paths round them, as their input type does).
    """
    require(n >= 16, "n", n, ">= 16")
    d = observations.dimension(policy.observation)
    half = n // 2
    inside = rng.uniform(-TRAINING_RANGE, TRAINING_RANGE, (half, d))
    big = OUTSIDE_FACTOR * TRAINING_RANGE
    outside = rng.uniform(-big, big, (n - half, d))
    j = np.argmax(np.abs(outside), axis=1)
    rows = np.arange(len(outside))
    v = outside[rows, j]
    outside[rows, j] = np.sign(v) * np.maximum(np.abs(v), TRAINING_RANGE * 1.01)
    alternating = np.where(np.arange(d) % 2 == 0, 1e3, -1e3)
    one_hot = np.zeros(d)
    one_hot[0] = 1e3
    extremes = np.stack([np.full(d, 1e3), np.full(d, -1e3), alternating, one_hot])
    outside[:4] = extremes
    outside[4:8] = -0.5 * extremes
    obs = np.concatenate([inside, outside])
    if not normalised and policy.obs_scale is not None:
        obs = obs / policy.obs_scale
    return obs


def observation_table(policy: MLPPolicy) -> list[dict]:
    """One row per input component: index, symbol, meaning, unit, obs_scale."""
    kind, n_ahead = observations.parse(policy.observation)
    paper = [("v_b", "body velocity ẋ_b(t)", "m/s"), ("v_w", "wheel velocity ẋ_w(t)", "m/s"),
             ("v_r", "road velocity ẋ_r(t) = (x_r(t) − x_r(t−dt))/dt", "m/s"),
             ("v_b_prev", "body velocity ẋ_b(t − dt)", "m/s"),
             ("v_w_prev", "wheel velocity ẋ_w(t − dt)", "m/s"),
             ("v_r_prev", "road velocity ẋ_r(t − dt)", "m/s")]
    rows = {
        "paper": paper,
        "state": [("x_b", "body displacement", "m"), ("x_w", "wheel displacement", "m"),
                  ("v_b", "body velocity", "m/s"), ("v_w", "wheel velocity", "m/s"),
                  ("x_r", "road height", "m"), ("v_r", "road velocity", "m/s")],
        "extended": paper + [("deflection", "suspension deflection x_b − x_w", "m"),
                             ("a_b", "body acceleration ẍ_b(t)", "m/s²")],
        "preview": paper + [(f"preview_{j}", f"road ahead x_r(t + {j}·dt) − x_r(t)", "m")
                            for j in range(1, n_ahead + 1)],
    }[kind]
    scale = policy.obs_scale
    return [{"index": i, "name": s, "meaning": m, "unit": u,
             "obs_scale": None if scale is None else float(scale[i])}
            for i, (s, m, u) in enumerate(rows)]


def output_table(options: ExportOptions) -> list[dict]:
    """One row per output column: index, name, meaning, unit."""
    p = options.params
    if options.actuator_map:
        return [{"index": 0, "name": "c_a", "unit": "N·s/m",
                 "meaning": f"added damping: {p.c_a_max:g}·a0 if a0 > 0 else "
                            f"{-p.c_a_min:g}·a0, a = clip(action, −1, 1)"},
                {"index": 1, "name": "k_a", "unit": "N/m",
                 "meaning": f"added stiffness: {p.k_a_max:g}·a1 if a1 > 0 else "
                            f"{-p.k_a_min:g}·a1"}]
    return [{"index": 0, "name": "a0", "unit": "-",
             "meaning": f"damping action in [−1, 1]; c_a = {p.c_a_max:g}·a0 if a0 > 0 else "
                        f"{-p.c_a_min:g}·a0 [N·s/m]"},
            {"index": 1, "name": "a1", "unit": "-",
             "meaning": f"stiffness action in [−1, 1]; k_a = {p.k_a_max:g}·a1 if a1 > 0 else "
                        f"{-p.k_a_min:g}·a1 [N/m]"}]


def check_policy(policy: MLPPolicy) -> MLPPolicy:
    """Raise `InputError` unless the policy is an exportable MLPPolicy."""
    if not isinstance(policy, MLPPolicy):
        raise InputError(f"--controller = {getattr(policy, 'name', policy)!r}: must be a learned "
                         "policy (pretrained, a .safetensors policy file or the authors' .pt); "
                         "classic laws are not MLPs")
    return policy


def journal_tag(name: str) -> str:
    """The `common.fileset` tag of bundle `name` (its journal folders: ``.NAME.export.*``)."""
    return f"{name}.export"
