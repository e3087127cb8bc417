"""A controller as an FMI 2.0 Co-Simulation FMU: a learned policy or a closed-form law.

The FMU is a sampled-data controller with direct feedthrough: at each communication
point its outputs are the controller applied to the inputs set for that point, and they
hold over the step (`fmi2DoStep` only advances time). Inputs, outputs and parameters:

=============  ================================================================================
variables      what
=============  ================================================================================
inputs         one per observation component, in the order and with the block names of
               `rollout.observations.layout` (``paper``: v_b, v_w, v_r, prev_v_b, prev_v_w,
               prev_v_r [m/s]; ``extended`` adds deflection [m], a_b [m/s2]; ``state``: the
               model's state x_b, x_w [m], v_b, v_w [m/s], then x_r [m], v_r [m/s]; a preview
               block p_1 … p_N [m], p_j = x_r(t + j·dt) − x_r(t))
outputs        k_a [N/m], c_a [N.s/m]: the setting (what the closed loop applies)
parameters     k_a_min, k_a_max [N/m], c_a_min, c_a_max [N.s/m]: the actuator bounds
               (defaults Table I); a law's gains and the passive damping c_b it adds to
=============  ================================================================================

A learned policy (`MLPPolicy`, quarter car) is the C export (`c_export`, float64, the
normalisation inside) behind the same steps as `MLPPolicy.act` and the action map:
inputs rounded to float32 (the network boundary), the network, a = clip(action, −1, 1),
c_a = c_a_max·a0 if a0 > 0 else −c_a_min·a0, k_a likewise from a1 (`vehicle.params`).
The closed-form laws (`LAWS`) are written in C operation for operation as their numpy
classes, so the FMU's (k_a, c_a) equals the law's ``actuator`` output; each is pinned
by tests/test_export_fmu.py. Laws without a closed form (LQR on the state: its force
realisation; the preview LQR and MPC) and car policies are refused.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..common.validation import InputError
from ..controllers.policy import MLPPolicy, load_policy
from ..roads.paper_grid import PAPER_DT
from ..rollout import observations
from ..vehicle.model import QuarterCar
from ..vehicle.params import PAPER, QuarterCarParams, action_to_actuator
from . import c_export
from .fmu import FmuModel, Variable, write_fmu
from .spec import ExportOptions, check_name

_SIGNALS = {
    "v_b": ("m/s", "body velocity v_b(t)"),
    "v_w": ("m/s", "wheel velocity v_w(t)"),
    "v_r": ("m/s", "road velocity (x_r(t) - x_r(t - dt))/dt"),
    "prev_v_b": ("m/s", "body velocity one control step earlier, v_b(t - dt)"),
    "prev_v_w": ("m/s", "wheel velocity one control step earlier, v_w(t - dt)"),
    "prev_v_r": ("m/s", "road velocity one control step earlier, v_r(t - dt)"),
    "deflection": ("m", "suspension deflection x_b - x_w"),
    "a_b": ("m/s2", "body acceleration (accelerometer, with the setting in force before t)"),
    "x_r": ("m", "road height under the wheel x_r(t)"),
    "x_b": ("m", "body displacement x_b(t)"),
    "x_w": ("m", "wheel displacement x_w(t)"),
}


@dataclass(frozen=True)
class Law:
    """A closed-form law in C: its observation set, gains and body."""

    observation: str
    """Observation set of its numpy class."""
    gains: tuple[tuple[str, str, str, float, float], ...]
    """(name, unit, description, lowest, highest allowed) of each gain parameter."""
    uses_c_b: bool
    """Its damper is c_b + c_a (the skyhook family): c_b is a parameter."""
    k_inputs: tuple[str, ...]
    """Inputs k_a depends on."""
    c_inputs: tuple[str, ...]
    """Inputs c_a depends on."""
    body: str
    """C statements that set k_a and c_a (locals: the inputs by name, d_dot = v_b − v_w,
    c_lo, c_hi, k_lo, k_hi, c_b and the gains by name)."""


_INF = float("inf")
_SKY = ("c_sky", "N.s/m", "skyhook damping coefficient", 0.0, _INF)
LAWS: dict[str, Law] = {
    "passive": Law("paper", (), False, (), (), "k_a = 0.0;\n    c_a = 0.0;"),
    "skyhook-onoff": Law("paper", (), False, (), ("v_b", "v_w"),
                         "k_a = 0.0;\n    c_a = v_b * d_dot > 0.0 ? c_hi : c_lo;"),
    "skyhook": Law("paper", (_SKY,), True, (), ("v_b", "v_w"),
                   "k_a = 0.0;\n    c_a = damping_for_force(-c_sky * v_b, d_dot, c_b, c_lo, "
                   "c_hi);"),
    "skyhook-stiffness": Law(
        "extended", (_SKY, ("stiffness_scale", "", "s: the stiffness states are s*k_a_max and "
                            "s*k_a_min", 0.0, 1.0)), True, ("v_b", "deflection"), ("v_b", "v_w"),
        "k_a = v_b * deflection > 0.0 ? stiffness_scale * k_hi : stiffness_scale * k_lo;\n"
        "    c_a = damping_for_force(-c_sky * v_b, d_dot, c_b, c_lo, c_hi);"),
    "groundhook": Law("paper", (("c_gnd", "N.s/m", "groundhook damping coefficient", 0.0,
                                 _INF),), True, (), ("v_b", "v_w"),
                      "k_a = 0.0;\n    c_a = damping_for_force(c_gnd * v_w, d_dot, c_b, c_lo, "
                      "c_hi);"),
    "hybrid": Law(
        "paper", (("gain", "N.s/m", "hybrid gain G", 0.0, _INF),
                  ("alpha", "", "skyhook share: 1 skyhook, 0 groundhook", 0.0, 1.0)),
        True, (), ("v_b", "v_w"),
        "k_a = 0.0;\n    c_a = damping_for_force(gain * (-alpha * (v_b * d_dot > 0.0 ? v_b : 0.0)"
        "\n        + (1 - alpha) * (-v_w * d_dot > 0.0 ? v_w : 0.0)), d_dot, c_b, c_lo, c_hi);"),
    "add": Law("extended", (), False, (), ("a_b", "v_b", "v_w"),
               "k_a = 0.0;\n    c_a = a_b * d_dot > 0.0 ? c_hi : c_lo;"),
    "add-stiffness": Law("extended", (), False, ("a_b", "deflection"), ("a_b", "v_b", "v_w"),
                         "k_a = a_b * deflection > 0.0 ? k_hi : k_lo;\n"
                         "    c_a = a_b * d_dot > 0.0 ? c_hi : c_lo;"),
    "sh-add": Law("extended", (("alpha", "rad/s", "crossover frequency between skyhook "
                                "(below) and ADD (above)", 0.0, _INF),), False, (),
                  ("a_b", "v_b", "v_w"),
                  "k_a = 0.0;\n    c_a = (a_b * a_b - alpha * alpha * (v_b * v_b) > 0.0\n"
                  "           ? a_b * d_dot > 0.0 : v_b * d_dot > 0.0) ? c_hi : c_lo;"),
}
"""The laws with a closed form, by `make_controller` name."""


def input_variables(observation: str, model: QuarterCar | None = None) -> list[Variable]:
    """One input per component of the observation set, named after its layout block."""
    model = model or QuarterCar()
    out = []
    for block, cols in observations.layout(observation, model.n_states,
                                           model.n_corners).items():
        if block == "state":
            names = list(model.state_names)
        elif block == "preview":
            names = [f"p_{j}" for j in range(1, cols.stop - cols.start + 1)]
        else:
            names = [block]
        for name in names:
            if name.startswith("p_"):
                unit, text = "m", f"road ahead x_r(t + {name[2:]}*dt) - x_r(t) (preview)"
            else:
                unit, text = _SIGNALS[name]
            out.append(Variable(name, "input", unit, text, 0.0))
    return out


def _bounds(params: QuarterCarParams) -> list[Variable]:
    return [Variable("k_a_min", "parameter", "N/m", "lower bound of k_a", params.k_a_min),
            Variable("k_a_max", "parameter", "N/m", "upper bound of k_a", params.k_a_max),
            Variable("c_a_min", "parameter", "N.s/m", "lower bound of c_a", params.c_a_min),
            Variable("c_a_max", "parameter", "N.s/m", "upper bound of c_a", params.c_a_max)]


def _outputs(k_deps: tuple[str, ...], c_deps: tuple[str, ...]) -> list[Variable]:
    return [Variable("k_a", "output", "N/m", "actuator stiffness setting", None, k_deps),
            Variable("c_a", "output", "N.s/m", "actuator damping setting", None, c_deps)]


def _checks(model_vars: list[Variable], inputs: list[Variable], float32: bool,
            ranges: dict[str, tuple[float, float]]) -> str:
    """C statements rejecting non-finite inputs and parameters outside their range."""
    lines = []
    if inputs:
        lim = "FLT_MAX" if float32 else "DBL_MAX"
        what = "finite (within the float32 range)" if float32 else "finite"
        lines += [f"    for (i = VR_{inputs[0].name}; i <= VR_{inputs[-1].name}; ++i)",
                  f"        if (!(fabs(r[i]) <= {lim})) {{ *why = \"{what}\"; return i; }}"]
    for v in model_vars:
        if v.causality != "parameter":
            continue
        lo, hi = ranges.get(v.name, (-np.inf, np.inf))
        cond = [f"isfinite(r[VR_{v.name}])"]
        text = ["finite"]
        if np.isfinite(lo) and np.isfinite(hi):
            cond.append(f"r[VR_{v.name}] >= {lo!r} && r[VR_{v.name}] <= {hi!r}")
            text = [f"in [{lo:g}, {hi:g}]"]
        elif np.isfinite(lo):
            cond.append(f"r[VR_{v.name}] >= {lo!r}")
            text = [f"finite and >= {lo:g}"]
        lines.append(f"    if (!({' && '.join(cond)})) {{ *why = \"{text[0]}\"; "
                     f"return VR_{v.name}; }}")
    lines += ["    if (!(r[VR_k_a_min] <= r[VR_k_a_max])) { *why = \"<= k_a_max\"; "
              "return VR_k_a_min; }",
              "    if (!(r[VR_c_a_min] <= r[VR_c_a_max])) { *why = \"<= c_a_max\"; "
              "return VR_c_a_min; }"]
    return "\n".join(lines)


_STATELESS = """void model_initialize(const double r[], double x[])
{
    (void)r;
    (void)x;
}

int model_step(const double r[], double x[], double t, double h, const char **why)
{
    (void)r;
    (void)x;
    (void)t;
    (void)h;
    (void)why;
    return -1;          /* stateless: the outputs hold over the step */
}
"""


def policy_model(policy: MLPPolicy, identifier: str, source: str = "") -> FmuModel:
    """The FMU model of a quarter-car `MLPPolicy` (see the module docstring)."""
    if policy.vehicle != "quarter":
        raise InputError(f"--controller = {policy.name!r}: drives the {policy.vehicle} car; "
                         "--format fmu takes quarter-car policies and laws")
    prefix = f"{identifier}_policy"
    check_name(prefix)
    header, csrc = c_export.generate(policy, prefix, ExportOptions(normalise=True),
                                     comment=source)
    inputs = input_variables(policy.observation)
    names = tuple(v.name for v in inputs)
    variables = [*inputs, *_outputs(names, names), *_bounds(PAPER)]
    model_c = f"""/* model.c: policy {policy.name!r} behind the FMU interface. Generated file. */
#include <float.h>
#include <math.h>
#include "model.h"
#include "{prefix}.h"

{_STATELESS}
static double clip1(double a) {{ return a < -1.0 ? -1.0 : (a > 1.0 ? 1.0 : a); }}

/* MLPPolicy.act (inputs rounded to float32, the network in float64), then the action map:
   a = clip(action, -1, 1); c_a = c_a_max*a0 if a0 > 0 else -c_a_min*a0, k_a from a1. */
int model_outputs(double r[], const double x[], const char **why)
{{
    double obs[{prefix.upper()}_N_OBS], a[{prefix.upper()}_N_OUT], a0, a1;
    int i;
    (void)x;
{_checks(variables, inputs, True, {})}
    for (i = 0; i < {prefix.upper()}_N_OBS; ++i) obs[i] = (double)(float)r[VR_{names[0]} + i];
    {prefix}_f64(obs, a);
    a0 = clip1(a[0]);
    a1 = clip1(a[1]);
    r[VR_c_a] = a0 > 0.0 ? r[VR_c_a_max] * a0 : -r[VR_c_a_min] * a0;
    r[VR_k_a] = a1 > 0.0 ? r[VR_k_a_max] * a1 : -r[VR_k_a_min] * a1;
    return -1;
}}
"""
    return FmuModel(
        identifier, f"suspensionlab policy {policy.name}",
        f"suspensionlab policy {policy.name!r} ({policy.observation} observation, "
        f"{len(inputs)} inputs) as a sampled-data controller: at each communication point "
        "the setting (k_a, c_a) is the policy applied to the inputs, held over the step.",
        tuple(variables), {"model.c": model_c, f"{prefix}.h": header, f"{prefix}.c": csrc},
        step_size=PAPER_DT)


def _locals(law: Law, inputs: list[str]) -> str:
    """C declarations of the values a law's body reads, and only those (no unused ones)."""
    values = {n: f"r[VR_{n}]" for n in inputs}
    values.update({g: f"r[VR_{g}]" for g, *_ in law.gains})
    values.update({"c_b": "r[VR_c_b]", "d_dot": "r[VR_v_b] - r[VR_v_w]",
                   "c_lo": "r[VR_c_a_min]", "c_hi": "r[VR_c_a_max]", "k_lo": "r[VR_k_a_min]",
                   "k_hi": "r[VR_k_a_max]"})
    used = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", law.body))
    return "\n".join(f"        const double {n} = {e};" for n, e in values.items()
                     if n in used)


def law_model(name: str, identifier: str, params: QuarterCarParams = PAPER) -> FmuModel:
    """The FMU model of the closed-form law `name` (a key of `LAWS`), its tuned gains."""
    from ..controllers.registry import make_controller

    law = LAWS[name]
    ctrl = make_controller(name, params)
    gains = ctrl.gains() if hasattr(ctrl, "gains") else {}
    inputs = input_variables(law.observation)
    variables = [*inputs, *_outputs(law.k_inputs, law.c_inputs), *_bounds(params)]
    ranges = {}
    for g, unit, text, lo, hi in law.gains:
        variables.append(Variable(g, "parameter", unit, text, gains[g]))
        ranges[g] = (lo, hi)
    if law.uses_c_b:
        variables.append(Variable("c_b", "parameter", "N.s/m", "passive damping the law's "
                                  "damper adds c_a to (total c_b + c_a)", params.c_b))
        ranges["c_b"] = (0.0, _INF)
    body = law.body.replace("\n", "\n    ")
    model_c = f"""/* model.c: the {name} law behind the FMU interface. Generated file. */
#include <float.h>
#include <math.h>
#include "model.h"

{_STATELESS}
/* c_a whose whole damper force -(c_b + c_a)*d_dot is closest to f (damping_for_force). */
static double damping_for_force(double f, double d_dot, double c_b, double lo, double hi)
{{
    double c = (d_dot != 0.0 ? -f / d_dot : -HUGE_VAL) - c_b;
    return c < lo ? lo : (c > hi ? hi : c);
}}

int model_outputs(double r[], const double x[], const char **why)
{{
    double k_a, c_a;
    int i;
    (void)x;
{_checks(variables, inputs, False, ranges)}
    {{
{_locals(law, [v.name for v in inputs])}
        {body}
    }}
    r[VR_k_a] = k_a;
    r[VR_c_a] = c_a;
    return -1;
}}
"""
    if "damping_for_force(" not in law.body:
        start = model_c.index("/* c_a whose")
        model_c = model_c[:start] + model_c[model_c.index("int model_outputs"):]
    return FmuModel(
        identifier, f"suspensionlab law {name}",
        f"suspensionlab's {name} law ({law.observation} observation) as a sampled-data "
        "controller: at each communication point the setting (k_a, c_a) is the law applied "
        "to the inputs, held over the step.",
        tuple(variables), {"model.c": model_c}, step_size=PAPER_DT)


def load_controller(spec: str) -> tuple[str, MLPPolicy | None]:
    """(law name, None) for a closed-form law, else ("", the policy) for --controller `spec`."""
    from ..controllers.registry import CONTROLLER_NAMES

    key = str(spec).strip().lower()
    if key in LAWS:
        return key, None
    if key in CONTROLLER_NAMES and key not in ("pretrained", "pretrained-preview"):
        raise InputError(f"--controller = {spec!r}: has no closed form for --format fmu; must be "
                         f"a learned policy or one of {', '.join(LAWS)}")
    policy = load_policy(spec)
    if not isinstance(policy, MLPPolicy):       # pragma: no cover - load_policy's contract
        raise InputError(f"--controller = {spec!r}: not a policy")
    return "", policy


def controller_model(spec: str, identifier: str = "policy") -> FmuModel:
    """The FMU model of --controller `spec`: a shipped or trained policy, or a law of `LAWS`."""
    check_name(identifier)
    law, policy = load_controller(spec)
    if law:
        return law_model(law, identifier)
    from .manifest import policy_path, sha256

    path = policy_path(spec)
    source = f"suspensionlab policy {spec!r}"
    if Path(path).is_file():
        source += f" (file {Path(path).name}, sha256 {sha256(path)})"
    return policy_model(policy, identifier, source)


def reference_outputs(spec: str, obs: np.ndarray) -> np.ndarray:
    """What the FMU of --controller `spec` outputs for observations (n, d): (n, 2) = (k_a, c_a),
    from the numpy controller (`MLPPolicy.act` and the action map, or the law's actuator)."""
    from ..controllers.registry import make_controller

    obs = np.asarray(obs, dtype=np.float64)
    law, policy = load_controller(spec)
    if law == "passive":
        return np.zeros((len(obs), 2))
    if law:
        k_a, c_a = make_controller(law).actuator(obs)
    else:
        k_a, c_a = action_to_actuator(policy.act(obs), PAPER)
    return np.stack([np.broadcast_to(k_a, (len(obs),)), np.broadcast_to(c_a, (len(obs),))],
                    axis=-1)


def export_controller_fmu(spec: str, path: str | Path, identifier: str = "policy") -> Path:
    """Write the controller FMU of --controller `spec` to `path` (a .fmu file)."""
    return write_fmu(controller_model(spec, identifier), path)
