"""A vehicle as an FMI 2.0 Co-Simulation FMU: a plant for someone else's controller.

`plant_model` takes the quarter car (here) or the half and full car (`fmu_plant_car`).

The FMU is `vehicle.quarter_car`'s linear model and its RK4 step, written in C operation
for operation as the numba kernel (`quarter_car.make_derivative`, `make_rk4`,
`outputs_kernel`), so that driven with the same road and settings it gives the native
record. Over a communication step [t, t + h] the inputs
are held (the seed's zero-order hold: one road sample and one setting per step) and the
step is integrated with ceil(h / `quarter_car.MAX_INTERNAL_DT`) equal RK4 steps, as the
native step integrates a road sub-step. Driven with the native closed loop's road and
settings, every output equals the native record's to 0.0 (tolerance 1e-9,
tests/test_export_fmu_plant.py).

=============  ================================================================================
variables      what
=============  ================================================================================
inputs         x_r [m] the road height under the wheel, v_r [m/s] the road velocity (felt only
               through the tyre damping c_w, 0 in Table I); the setting: k_a [N/m], c_a
               [N.s/m], clipped to the bounds (the seed's actuator), or u [N], clipped to
               ±F_max (the force actuator, ``QuarterCar(force_max=...)``)
outputs        the state x_b, x_w [m], v_b, v_w [m/s] and the record's outputs at that state
               with the current inputs: a_b [m/s2], deflection [m], suspension_force,
               actuator_force, tyre_force [N], actuator_power [W] (`QuarterCar.outputs`);
               a_b_mid [m/s2], ẍ_b at the middle of the last internal RK4 step (the native
               true-time sample when a communication step is one internal step)
parameters     m_b, m_w [kg], k_b, k_w [N/m], c_b, c_w [N.s/m] and the actuator's bounds
               (k_a_min … c_a_max, or F_max), defaults the model's; checked as
               `QuarterCarParams` checks them
=============  ================================================================================

The state starts at rest on the road height the input x_r has when initialization ends
(`QuarterCar.initial_state`). The outputs at a communication point are those of the
native record's row at that instant: the state there, with the setting and road height
set for the step that starts there (direct feedthrough from the inputs).
"""

from __future__ import annotations

from pathlib import Path

from ..common.validation import InputError
from ..roads.paper_grid import PAPER_DT
from ..vehicle.corner_car import CornerCar
from ..vehicle.model import QuarterCar
from ..vehicle.quarter_car import MAX_INTERNAL_DT
from .fmu import FmuModel, Variable, write_fmu
from .fmu_plant_car import bound_variables, car_plant_model
from .spec import check_name

_OUTPUTS = (
    ("x_b", "m", "body displacement (from the static equilibrium)", ()),
    ("x_w", "m", "wheel displacement", ()),
    ("v_b", "m/s", "body velocity", ()),
    ("v_w", "m/s", "wheel velocity", ()),
    ("a_b", "m/s2", "body acceleration with the current setting", ("SETTING",)),
    ("deflection", "m", "suspension deflection x_b - x_w", ()),
    ("suspension_force", "N", "suspension force on the body (passive and actuator)",
     ("SETTING",)),
    ("actuator_force", "N", "the actuator's part of the suspension force", ("SETTING",)),
    ("actuator_power", "W", "actuator_force * (v_b - v_w)", ("SETTING",)),
    ("tyre_force", "N", "dynamic tyre force k_w*(x_r - x_w) + c_w*(v_r - v_w)",
     ("x_r", "v_r")),
    ("a_b_mid", "m/s2", "body acceleration at the middle of the last internal RK4 step of "
     "the last communication step (0 before the first step)", None),
)
_PARAMS = (
    ("m_b", "kg", "sprung (quarter body) mass", "> 0"),
    ("m_w", "kg", "unsprung (wheel) mass", "> 0"),
    ("k_b", "N/m", "passive suspension stiffness", "> 0"),
    ("c_b", "N.s/m", "passive suspension damping", ">= 0"),
    ("k_w", "N/m", "tyre stiffness", "> 0"),
    ("c_w", "N.s/m", "tyre damping", ">= 0"),
)


def _variables(model: QuarterCar) -> list[Variable]:
    p = model.params
    force = model.force_max is not None
    setting = ("u",) if force else ("k_a", "c_a")
    out = [Variable("x_r", "input", "m", "road height under the wheel (held over the step)",
                    0.0),
           Variable("v_r", "input", "m/s", "road velocity, felt through c_w (held over the "
                    "step)", 0.0)]
    if force:
        out.append(Variable("u", "input", "N", "actuator force on the body (-u on the wheel), "
                            "clipped to [-F_max, F_max]", 0.0))
    else:
        out += [Variable("k_a", "input", "N/m", "actuator stiffness, clipped to "
                         "[k_a_min, k_a_max]", 0.0),
                Variable("c_a", "input", "N.s/m", "actuator damping, clipped to "
                         "[c_a_min, c_a_max]", 0.0)]
    inputs = tuple(v.name for v in out)
    for name, unit, text, deps in _OUTPUTS:
        if deps is None:                       # a value of the last step: no feedthrough
            out.append(Variable(name, "output", unit, text, None, (), ()))
            continue
        direct = tuple(d for d in inputs if d in deps or ("SETTING" in deps and d in setting))
        out.append(Variable(name, "output", unit, text, None, direct, inputs))
    for name, unit, text, _ in _PARAMS:
        out.append(Variable(name, "parameter", unit, text, float(getattr(p, name))))
    return out + bound_variables(p, model.force_max,
                                 "force actuator bound")


def _checks(force: bool) -> str:
    """C statements: inputs finite, parameters as `QuarterCarParams` (and F_max) require."""
    lines = ["    for (i = VR_x_r; i <= VR_" + ("u" if force else "c_a") + "; ++i)",
             '        if (!isfinite(r[i])) { *why = "finite"; return i; }',
             "    for (i = VR_m_b; i < MODEL_N_REAL; ++i)",
             '        if (!isfinite(r[i])) { *why = "finite"; return i; }']
    for name, _, _, rule in _PARAMS:
        op = ">" if rule == "> 0" else ">="
        lines.append(f'    if (!(r[VR_{name}] {op} 0.0)) {{ *why = "{rule}"; '
                     f"return VR_{name}; }}")
    if force:
        lines.append('    if (!(r[VR_F_max] > 0.0)) { *why = "> 0"; return VR_F_max; }')
    else:
        lines += [
            '    if (!(r[VR_k_a_min] <= r[VR_k_a_max])) { *why = "<= k_a_max"; '
            "return VR_k_a_min; }",
            '    if (!(r[VR_c_a_min] <= r[VR_c_a_max])) { *why = "<= c_a_max"; '
            "return VR_c_a_min; }",
            '    if (!(r[VR_k_b] + r[VR_k_a_min] > 0.0)) { *why = "> -k_b so that k_b + k_a '
            'stays positive"; return VR_k_a_min; }',
            '    if (!(r[VR_c_b] + r[VR_c_a_min] >= 0.0)) { *why = ">= -c_b so that c_b + c_a '
            'stays non-negative"; return VR_c_a_min; }']
    return "\n".join(lines)


def _model_c(force: bool) -> str:
    """model.c of the quarter-car plant (the force actuator's variant with `force`)."""
    if force:
        setting = ("    const double u = clip(r[VR_u], -r[VR_F_max], r[VR_F_max]);\n"
                   "    const double k_a = 0.0, c_a = 0.0;")
        plus_u, f_a = "\n    F = F + u;", "u"
        u_arg, u_param = ", u", ", double u"
        f_s = "f_s + u"
    else:
        setting = ("    const double k_a = clip(r[VR_k_a], r[VR_k_a_min], r[VR_k_a_max]);\n"
                   "    const double c_a = clip(r[VR_c_a], r[VR_c_a_min], r[VR_c_a_max]);")
        plus_u, f_a = "", "-k_a * d - c_a * d_dot"
        u_arg = u_param = ""
        f_s = "f_s"
    return f"""/* model.c: the quarter car (vehicle.quarter_car) behind the FMU interface.
 * Generated file. The derivative, RK4 step and outputs follow the numba kernels operation
 * for operation: state x = (x_b, x_w, v_b, v_w), F = -K*d - C*d_dot, K = k_b + k_a,
 * C = c_b + c_a (+ u on the body, -u on the wheel, with the force actuator). */
#include <math.h>
#include "model.h"

#define MAX_INTERNAL_DT {MAX_INTERNAL_DT!r}

static double clip(double v, double lo, double hi) {{ return v < lo ? lo : (v > hi ? hi : v); }}

static void derivative(const double s[4], double K, double C, double f_r{u_param},
                       const double r[], double ds[4])
{{
    double F = -K * (s[0] - s[1]) - C * (s[2] - s[3]);{plus_u}
    ds[0] = s[2];
    ds[1] = s[3];
    ds[2] = F / r[VR_m_b];
    ds[3] = (-F + f_r - r[VR_k_w] * s[1] - r[VR_c_w] * s[3]) / r[VR_m_w];
}}

static void rk4(double s[4], double h, double K, double C, double f_r{u_param},
                const double r[])
{{
    double k1[4], k2[4], k3[4], k4[4], t[4], w;
    int j;
    derivative(s, K, C, f_r{u_arg}, r, k1);
    for (j = 0; j < 4; ++j) t[j] = s[j] + 0.5 * h * k1[j];
    derivative(t, K, C, f_r{u_arg}, r, k2);
    for (j = 0; j < 4; ++j) t[j] = s[j] + 0.5 * h * k2[j];
    derivative(t, K, C, f_r{u_arg}, r, k3);
    for (j = 0; j < 4; ++j) t[j] = s[j] + h * k3[j];
    derivative(t, K, C, f_r{u_arg}, r, k4);
    w = h / 6.0;
    for (j = 0; j < 4; ++j) s[j] = s[j] + w * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
}}

/* ddot x_b at the middle of the RK4 step from s0 to s1: the step's cubic Hermite
 * interpolant, 0.5*(s0 + s1) + h/8*(f(s0) - f(s1)) (quarter_car.midpoint_a_b). */
static double midpoint(const double s0[4], const double s1[4], double h, double K, double C,
                       double f_r{u_param}, const double r[])
{{
    double f0[4], f1[4], t[4];
    const double q = 0.125 * h;
    int j;
    derivative(s0, K, C, f_r{u_arg}, r, f0);
    derivative(s1, K, C, f_r{u_arg}, r, f1);
    for (j = 0; j < 4; ++j) t[j] = 0.5 * (s0[j] + s1[j]) + q * (f0[j] - f1[j]);
    derivative(t, K, C, f_r{u_arg}, r, f0);
    return f0[2];
}}

static int check(const double r[], const char **why)
{{
    int i;
{_checks(force)}
    return -1;
}}

void model_initialize(const double r[], double x[])
{{
    x[0] = r[VR_x_r];           /* at rest on the road (QuarterCar.initial_state) */
    x[1] = r[VR_x_r];
    x[2] = 0.0;
    x[3] = 0.0;
    x[4] = 0.0;                 /* a_b_mid: none before the first step */
}}

int model_outputs(double r[], const double x[], const char **why)
{{
    int bad = check(r, why);
    if (bad >= 0) return bad;
    {{
{setting}
        const double d = x[0] - x[1], d_dot = x[2] - x[3];
        const double f_s = -(r[VR_k_b] + k_a) * d - (r[VR_c_b] + c_a) * d_dot;
        const double f_a = {f_a};
        (void)k_a;
        (void)c_a;
        r[VR_x_b] = x[0];
        r[VR_x_w] = x[1];
        r[VR_v_b] = x[2];
        r[VR_v_w] = x[3];
        r[VR_a_b] = ({f_s}) / r[VR_m_b];
        r[VR_deflection] = d;
        r[VR_suspension_force] = {f_s};
        r[VR_actuator_force] = f_a;
        r[VR_actuator_power] = f_a * d_dot;
        r[VR_tyre_force] = r[VR_k_w] * (r[VR_x_r] - x[1]) + r[VR_c_w] * (r[VR_v_r] - x[3]);
        r[VR_a_b_mid] = x[4];
    }}
    return -1;
}}

int model_step(const double r[], double x[], double t, double h, const char **why)
{{
    int bad = check(r, why), n, k, j;
    double step, s0[4];
    (void)t;
    if (bad >= 0) return bad;
    if (h <= 0.0) return -1;
    n = (int)ceil(h / MAX_INTERNAL_DT - 1e-9);
    if (n < 1) n = 1;
    step = h / n;
    {{
{setting}
        const double K = r[VR_k_b] + k_a, C = r[VR_c_b] + c_a;
        const double f_r = r[VR_k_w] * r[VR_x_r] + r[VR_c_w] * r[VR_v_r];
        for (k = 0; k < n; ++k) {{
            for (j = 0; j < 4; ++j) s0[j] = x[j];
            rk4(x, step, K, C, f_r{u_arg}, r);
        }}
        x[4] = midpoint(s0, x, step, K, C, f_r{u_arg}, r);
    }}
    return -1;
}}
"""


def plant_model(vehicle, identifier: str = "plant") -> FmuModel:
    """The FMU model of a vehicle: the quarter car here, the half and full car by
    `fmu_plant_car` (the seed's or the force actuator; the linear plant only)."""
    check_name(identifier)
    if not isinstance(vehicle, (QuarterCar, CornerCar)):
        raise InputError(f"--vehicle = {getattr(vehicle, 'name', vehicle)!r}: the plant FMU "
                         "is for quarter, half or full")
    if vehicle.params.nonlinear.active:
        raise InputError("--set nonlinear.*: the plant FMU is the linear model; drop the "
                         "nonlinear terms")
    if isinstance(vehicle, CornerCar):
        return car_plant_model(vehicle, identifier)
    force = vehicle.force_max is not None
    actuator = f"the force actuator (F_max {vehicle.force_max:g} N)" if force else \
        "the seed's (k_a, c_a) actuator"
    return FmuModel(
        identifier, "suspensionlab quarter car",
        f"suspensionlab's quarter car with {actuator}: road height and setting held over "
        "each communication step, RK4 inside; outputs the state and the suspension, "
        "actuator and tyre forces.",
        tuple(_variables(vehicle)), {"model.c": _model_c(force)}, n_states=5, step_size=PAPER_DT)


def export_plant_fmu(vehicle, path: str | Path, identifier: str = "plant") -> Path:
    """Write the plant FMU of `vehicle` to `path` (a .fmu file)."""
    return write_fmu(plant_model(vehicle, identifier), path)
