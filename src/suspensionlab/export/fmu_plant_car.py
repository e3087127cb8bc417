"""The half and full car as FMI 2.0 Co-Simulation FMUs: plants for someone else's controller.

The FMU is `vehicle.car`'s equations (`make_equations`: the corner forces, the body's
M q̈ = Tᵀ F, the wheels) and its RK4 step, written in C operation for operation as the
numba kernels, with the geometry built from the parameters as the parameter dataclass's
``geometry()`` builds it. Over a communication step the inputs are held and the step is
integrated with ceil(h / `quarter_car.MAX_INTERNAL_DT`) equal RK4 steps, as the native step
integrates a road sub-step (tests/test_export_fmu_plant.py: the records agree to 1e-9).

=============  ================================================================================
variables      what (``<c>`` a corner: f, r for the half car; fl, fr, rl, rr for the full car)
=============  ================================================================================
inputs         x_r_<c> [m] road height under each wheel, v_r_<c> [m/s] its velocity (felt
               through the tyre damping only); the setting in the model's order: c_a_<c>
               [N.s/m], k_a_<c> [N/m] clipped to the bounds, or u_<c> [N] clipped to ±F_max
outputs        the state by the model's names (z, theta[, phi] [m, rad], z_w_<c> [m], their
               rates; ISO 8855: z up, pitch positive nose down, roll positive right side
               down); a_b [m/s2] heave, a_pitch[, a_roll] [rad/s2], a_seat [m/s2];
               per corner deflection_<c> [m], suspension_force_<c>, actuator_force_<c>,
               tyre_force_<c> [N], actuator_power_<c> [W]; and a_b_mid, a_pitch_mid[,
               a_roll_mid], a_seat_mid: the body's accelerations at the middle of the last
               internal RK4 step (the native true-time samples when a communication step is
               one internal step)
parameters     every field of the parameter dataclass that the equations read (masses,
               inertias, lengths, springs, dampers, tyres, anti-roll bars, seat position) and
               the actuator bounds (k_a_min … c_a_max, or F_max), checked as the dataclass
               checks them
=============  ================================================================================

The state starts at rest with each wheel on its road height and the body fitted to them by
least squares (`CornerCar.initial_state`; exactly level when all heights are equal).
"""

from __future__ import annotations

from ..roads.paper_grid import PAPER_DT
from ..vehicle.car import PITCH_ARM, ROLL_ARM
from ..vehicle.corner_car import CornerCar
from ..vehicle.full_car import FullCarParams
from ..vehicle.quarter_car import MAX_INTERNAL_DT
from .fmu import FmuModel, Variable

_UNITS = {"m_s": "kg", "I_y": "kg.m2", "I_x": "kg.m2", "a": "m", "b": "m", "t_f": "m",
          "t_r": "m", "m_wf": "kg", "m_wr": "kg", "k_sf": "N/m", "k_sr": "N/m",
          "c_sf": "N.s/m", "c_sr": "N.s/m", "k_tf": "N/m", "k_tr": "N/m", "c_tf": "N.s/m",
          "c_tr": "N.s/m", "k_arb_f": "N/m", "k_arb_r": "N/m", "x_seat": "m", "y_seat": "m"}
"""Unit of each parameter field the FMU exposes."""
_POSITIVE = ("m_s", "I_y", "I_x", "a", "b", "t_f", "t_r", "m_wf", "m_wr", "k_sf", "k_sr",
             "k_tf", "k_tr")
_NONNEGATIVE = ("c_sf", "c_sr", "c_tf", "c_tr", "k_arb_f", "k_arb_r")


def _fields(vehicle: CornerCar) -> tuple[str, ...]:
    """The parameter fields of `vehicle` the FMU exposes, in the dataclass's order."""
    return tuple(n for n in _UNITS if hasattr(vehicle.params, n))


def _geometry_c(full: bool) -> str:
    """C statements filling the geometry from r[] as ``geometry()`` does (half or full): each
    corner's position (x forward, y to the left) and the seat's, turned into rows of T by
    `car.point_lever`'s arms (`car.PITCH_ARM`, `car.ROLL_ARM`: ISO 8855, the one place the
    sign convention is stated; the same products, so the same numbers to the bit)."""
    arms = (f"    const double pitch_arm = {PITCH_ARM!r}, roll_arm = {ROLL_ARM!r};"
            "  /* ISO 8855 */")
    if not full:
        return arms + """
    const double x[2] = {r[VR_a], -r[VR_b]};   /* front, rear axle ahead of the CG */
    int c;
    for (c = 0; c < 2; ++c) { g->T[c][0] = 1.0; g->T[c][1] = pitch_arm * x[c]; }
    (void)roll_arm;
    g->m_body[0] = r[VR_m_s]; g->m_body[1] = r[VR_I_y];
    g->k_s[0] = r[VR_k_sf]; g->k_s[1] = r[VR_k_sr];
    g->c_s[0] = r[VR_c_sf]; g->c_s[1] = r[VR_c_sr];
    g->m_w[0] = r[VR_m_wf]; g->m_w[1] = r[VR_m_wr];
    g->k_t[0] = r[VR_k_tf]; g->k_t[1] = r[VR_k_tr];
    g->c_t[0] = r[VR_c_tf]; g->c_t[1] = r[VR_c_tr];
    g->seat[0] = 1.0; g->seat[1] = pitch_arm * r[VR_x_seat];"""
    return arms + """
    const double a = r[VR_a], b = r[VR_b], yf = r[VR_t_f] / 2.0, yr = r[VR_t_r] / 2.0;
    const double x[4] = {a, a, -b, -b}, y[4] = {yf, -yf, yr, -yr};   /* fl, fr, rl, rr */
    int c;
    for (c = 0; c < 4; ++c) {
        g->T[c][0] = 1.0; g->T[c][1] = pitch_arm * x[c]; g->T[c][2] = roll_arm * y[c];
    }
    g->m_body[0] = r[VR_m_s]; g->m_body[1] = r[VR_I_y]; g->m_body[2] = r[VR_I_x];
    for (c = 0; c < 4; ++c) {
        const int front = c < 2;
        g->k_s[c] = front ? r[VR_k_sf] : r[VR_k_sr];
        g->c_s[c] = front ? r[VR_c_sf] : r[VR_c_sr];
        g->m_w[c] = front ? r[VR_m_wf] : r[VR_m_wr];
        g->k_t[c] = front ? r[VR_k_tf] : r[VR_k_tr];
        g->c_t[c] = front ? r[VR_c_tf] : r[VR_c_tr];
    }
    g->k_arb[0][0] = g->k_arb[1][1] = r[VR_k_arb_f];
    g->k_arb[0][1] = g->k_arb[1][0] = -r[VR_k_arb_f];
    g->k_arb[2][2] = g->k_arb[3][3] = r[VR_k_arb_r];
    g->k_arb[2][3] = g->k_arb[3][2] = -r[VR_k_arb_r];
    g->seat[0] = 1.0; g->seat[1] = pitch_arm * r[VR_x_seat];
    g->seat[2] = roll_arm * r[VR_y_seat];"""


def _checks(vehicle: CornerCar, inputs: tuple[str, ...]) -> str:
    """C statements: inputs and parameters finite, the dataclass's rules on the parameters."""
    force = vehicle.force_max is not None
    lines = [f"    for (i = VR_{inputs[0]}; i <= VR_{inputs[-1]}; ++i)",
             '        if (!isfinite(r[i])) { *why = "finite"; return i; }',
             f"    for (i = VR_{_fields(vehicle)[0]}; i < MODEL_N_REAL; ++i)",
             '        if (!isfinite(r[i])) { *why = "finite"; return i; }']
    names = _fields(vehicle)
    for n in _POSITIVE:
        if n in names:
            lines.append(f'    if (!(r[VR_{n}] > 0.0)) {{ *why = "> 0"; return VR_{n}; }}')
    for n in _NONNEGATIVE:
        if n in names:
            lines.append(f'    if (!(r[VR_{n}] >= 0.0)) {{ *why = ">= 0"; return VR_{n}; }}')
    if force:
        lines.append('    if (!(r[VR_F_max] > 0.0)) { *why = "> 0"; return VR_F_max; }')
        return "\n".join(lines)
    lines += ['    if (!(r[VR_k_a_min] <= r[VR_k_a_max])) { *why = "<= k_a_max"; '
              "return VR_k_a_min; }",
              '    if (!(r[VR_c_a_min] <= r[VR_c_a_max])) { *why = "<= c_a_max"; '
              "return VR_c_a_min; }"]
    for k in ("k_sf", "k_sr"):
        lines.append(f'    if (!(r[VR_{k}] + r[VR_k_a_min] > 0.0)) {{ *why = "> -{k} so that '
                     f'{k} + k_a stays positive"; return VR_k_a_min; }}')
    for c in ("c_sf", "c_sr"):
        lines.append(f'    if (!(r[VR_{c}] + r[VR_c_a_min] >= 0.0)) {{ *why = ">= -{c} so '
                     f'that {c} + c_a stays non-negative"; return VR_c_a_min; }}')
    return "\n".join(lines)


def _variables(vehicle: CornerCar) -> list[Variable]:
    corners, D = vehicle.corner_names, vehicle.geometry.n_dof
    out = [Variable(f"x_r_{c}", "input", "m", f"road height under wheel {c} (held over the "
                    "step)", 0.0) for c in corners]
    out += [Variable(f"v_r_{c}", "input", "m/s", f"road velocity under wheel {c}, felt "
                     "through the tyre damping (held over the step)", 0.0) for c in corners]
    for name in vehicle.actuator_names:
        kind, corner = name.rsplit("_", 1)
        text = {"c_a": ("N.s/m", f"actuator damping at {corner}, clipped to [c_a_min, "
                        "c_a_max]"),
                "k_a": ("N/m", f"actuator stiffness at {corner}, clipped to [k_a_min, "
                        "k_a_max]"),
                "u": ("N", f"actuator force on the body at {corner} (-u on the wheel), "
                      "clipped to [-F_max, F_max]")}[kind]
        out.append(Variable(name, "input", text[0], text[1], 0.0))
    inputs = tuple(v.name for v in out)
    setting = tuple(vehicle.actuator_names)

    def output(name, unit, text, deps=setting):
        out.append(Variable(name, "output", unit, text, None, deps, inputs))

    rot = ("rad", "rad/s", "rad/s2")
    for i, s in enumerate(vehicle.state_names):
        body = i % (D + len(corners)) < D
        angular = body and i % (D + len(corners)) > 0
        rate = i >= D + len(corners)
        unit = rot[1 if rate else 0] if angular else ("m/s" if rate else "m")
        output(s, unit, f"state {s}", ())
    output("a_b", "m/s2", "heave acceleration with the current setting")
    output("a_pitch", "rad/s2", "pitch acceleration with the current setting")
    if D == 3:
        output("a_roll", "rad/s2", "roll acceleration with the current setting")
    output("a_seat", "m/s2", "acceleration at the seat with the current setting")
    for c in corners:
        output(f"deflection_{c}", "m", f"suspension deflection at {c}", ())
        output(f"suspension_force_{c}", "N", f"suspension force on the body at {c}")
        output(f"actuator_force_{c}", "N", f"the actuator's part of it at {c}")
        output(f"actuator_power_{c}", "W", f"actuator force times deflection rate at {c}")
        output(f"tyre_force_{c}", "N", f"dynamic tyre force at {c}",
               (f"x_r_{c}", f"v_r_{c}"))
    mids = ["a_b_mid", "a_pitch_mid", *(["a_roll_mid"] if D == 3 else []), "a_seat_mid"]
    for m in mids:
        out.append(Variable(m, "output", "rad/s2" if "pitch" in m or "roll" in m else "m/s2",
                            f"{m[:-4]} at the middle of the last internal RK4 step of the "
                            "last communication step (0 before the first step)", None, (), ()))
    p = vehicle.params
    for n in _fields(vehicle):
        out.append(Variable(n, "parameter", _UNITS[n], f"{n} (`{type(p).__name__}`)",
                            float(getattr(p, n))))
    return out + bound_variables(p, vehicle.force_max,
                                 "force actuator bound per corner")


def bound_variables(p, force_max: float | None, force_text: str) -> list[Variable]:
    """The actuator's bounds as FMU parameters: F_max for the force actuator, else the
    (k_a, c_a) bounds of `p` (`ActuatorBounds`); the plant FMUs of every vehicle share them."""
    if force_max is not None:
        return [Variable("F_max", "parameter", "N", force_text, float(force_max))]
    return [Variable("k_a_min", "parameter", "N/m", "lower bound of k_a", p.k_a_min),
            Variable("k_a_max", "parameter", "N/m", "upper bound of k_a", p.k_a_max),
            Variable("c_a_min", "parameter", "N.s/m", "lower bound of c_a", p.c_a_min),
            Variable("c_a_max", "parameter", "N.s/m", "upper bound of c_a", p.c_a_max)]


def _model_c(vehicle: CornerCar) -> str:
    """model.c of the half or full car plant (with its actuator)."""
    g = vehicle.geometry
    nc, nd = g.n_corners, g.n_dof
    full = isinstance(vehicle.params, FullCarParams)
    force = vehicle.force_max is not None
    corners = vehicle.corner_names
    if force:
        setting = "\n".join(
            f"    u[{i}] = clip(r[VR_u_{c}], -r[VR_F_max], r[VR_F_max]); k_a[{i}] = 0.0; "
            f"c_a[{i}] = 0.0;" for i, c in enumerate(corners))
    else:
        setting = "\n".join(
            f"    c_a[{i}] = clip(r[VR_c_a_{c}], r[VR_c_a_min], r[VR_c_a_max]);\n"
            f"    k_a[{i}] = clip(r[VR_k_a_{c}], r[VR_k_a_min], r[VR_k_a_max]); u[{i}] = 0.0;"
            for i, c in enumerate(corners))
    road = "\n".join(f"    x_r[{i}] = r[VR_x_r_{c}]; v_r[{i}] = r[VR_v_r_{c}];"
                     for i, c in enumerate(corners))
    plus_u = "            F[c] += u[c];\n" if force else ""
    f_a = "u[c]" if force else "-k_a[c] * dfl[c] - c_a[c] * dfl_dot[c]"
    states = "\n".join(f"    r[VR_{s}] = x[{i}];" for i, s in enumerate(vehicle.state_names))
    body = ["a_b", "a_pitch", *(["a_roll"] if nd == 3 else [])]
    acc = "\n".join(f"    r[VR_{n}] = ds[V0 + {d}];" for d, n in enumerate(body))
    mids = "\n".join(f"    r[VR_{n}_mid] = x[NS + {d}];" for d, n in enumerate(body))
    per_corner = "\n".join(
        f"    r[VR_deflection_{c}] = dfl[{i}];\n"
        f"    r[VR_suspension_force_{c}] = F[{i}];\n"
        f"    r[VR_actuator_force_{c}] = fa[{i}];\n"
        f"    r[VR_actuator_power_{c}] = fa[{i}] * dfl_dot[{i}];\n"
        f"    r[VR_tyre_force_{c}] = g.k_t[{i}] * (x_r[{i}] - x[W0 + {i}]) + g.c_t[{i}] * "
        f"(v_r[{i}] - x[U0 + {i}]);" for i, c in enumerate(corners))
    return f"""/* model.c: the {vehicle.name} car (vehicle.car) behind the FMU interface.
 * Generated file. The derivative, RK4 step and outputs follow the numba kernels operation
 * for operation: state s = (q, z_w, q_dot, z_w_dot), corner forces
 * F_c = -K_c d_c - C_c d_dot_c - sum_j k_arb[c][j] d_j (+ u_c), M q_ddot = T^T F,
 * m_w z_w_ddot = -F + k_t (x_r - z_w) + c_t (v_r - z_w_dot). */
#include <math.h>
#include "model.h"

#define MAX_INTERNAL_DT {MAX_INTERNAL_DT!r}
#define NC {nc}
#define ND {nd}
#define NS {2 * (nc + nd)}
#define W0 ND
#define V0 (ND + NC)
#define U0 (2 * ND + NC)

typedef struct {{
    double T[NC][ND], m_body[ND], inv_m_body[ND], k_s[NC], c_s[NC], m_w[NC], inv_m_w[NC];
    double k_t[NC], c_t[NC], k_arb[NC][NC], seat[ND];
}} Geometry;

static double clip(double v, double lo, double hi) {{ return v < lo ? lo : (v > hi ? hi : v); }}

static void geometry(const double r[], Geometry *g)
{{
    int i, j;
    for (i = 0; i < NC; ++i) for (j = 0; j < NC; ++j) g->k_arb[i][j] = 0.0;
{_geometry_c(full)}
    for (i = 0; i < ND; ++i) g->inv_m_body[i] = 1.0 / g->m_body[i];
    for (i = 0; i < NC; ++i) g->inv_m_w[i] = 1.0 / g->m_w[i];
}}

static void setting(const double r[], double c_a[NC], double k_a[NC], double u[NC])
{{
{setting}
}}

/* s_dot into out; F, dfl, dfl_dot the corner forces, deflections and their rates. */
static void derivative(const double s[], const double K[NC], const double C[NC],
                       const double f_r[NC], const double u[NC], const Geometry *g,
                       double F[NC], double dfl[NC], double dfl_dot[NC], double out[NS])
{{
    int c, d, j;
    (void)u;
    for (c = 0; c < NC; ++c) {{
        double z = -s[W0 + c], v = -s[U0 + c];
        for (d = 0; d < ND; ++d) {{
            z += g->T[c][d] * s[d];
            v += g->T[c][d] * s[V0 + d];
        }}
        dfl[c] = z;
        dfl_dot[c] = v;
        F[c] = -K[c] * z - C[c] * v;
{plus_u}    }}
    for (c = 0; c < NC; ++c)
        for (j = 0; j < NC; ++j) F[c] -= g->k_arb[c][j] * dfl[j];
    for (d = 0; d < ND; ++d) {{
        double acc = 0.0;
        for (c = 0; c < NC; ++c) acc += g->T[c][d] * F[c];
        out[d] = s[V0 + d];
        out[V0 + d] = acc * g->inv_m_body[d];
    }}
    for (c = 0; c < NC; ++c) {{
        out[W0 + c] = s[U0 + c];
        out[U0 + c] = (-F[c] + f_r[c] - g->k_t[c] * s[W0 + c] - g->c_t[c] * s[U0 + c])
                      * g->inv_m_w[c];
    }}
}}

static void axpy(double out[NS], const double s[], double a, const double k[NS])
{{
    int j;
    for (j = 0; j < NS; ++j) out[j] = s[j] + a * k[j];
}}

static void rk4(double s[], double h, const double K[NC], const double C[NC],
                const double f_r[NC], const double u[NC], const Geometry *g)
{{
    double k1[NS], k2[NS], k3[NS], k4[NS], t[NS], F[NC], dfl[NC], dd[NC], h6;
    int j;
    derivative(s, K, C, f_r, u, g, F, dfl, dd, k1);
    axpy(t, s, 0.5 * h, k1);
    derivative(t, K, C, f_r, u, g, F, dfl, dd, k2);
    axpy(t, s, 0.5 * h, k2);
    derivative(t, K, C, f_r, u, g, F, dfl, dd, k3);
    axpy(t, s, h, k3);
    derivative(t, K, C, f_r, u, g, F, dfl, dd, k4);
    h6 = h / 6.0;
    for (j = 0; j < NS; ++j) s[j] = s[j] + h6 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
}}

static int check(const double r[], const char **why)
{{
    int i;
{_checks(vehicle, tuple(v.name for v in _variables(vehicle) if v.causality == "input"))}
    return -1;
}}

void model_initialize(const double r[], double x[])
{{
    /* At rest, each wheel on its road, the body fitted by least squares (T^T T q = T^T x_r),
       exactly level when every height is the same. */
    Geometry g;
    double A[ND][ND], q[ND], x_r[NC];
    int c, d, e, level = 1;
    geometry(r, &g);
    for (c = 0; c < NC; ++c) x_r[c] = r[VR_x_r_{corners[0]} + c];
    for (c = 1; c < NC; ++c) if (x_r[c] != x_r[0]) level = 0;
    for (d = 0; d < ND; ++d) {{
        q[d] = 0.0;
        for (c = 0; c < NC; ++c) q[d] += g.T[c][d] * x_r[c];
        for (e = 0; e < ND; ++e) {{
            A[d][e] = 0.0;
            for (c = 0; c < NC; ++c) A[d][e] += g.T[c][d] * g.T[c][e];
        }}
    }}
    for (d = 0; d < ND; ++d)                       /* Gauss (A is positive definite) */
        for (e = d + 1; e < ND; ++e) {{
            const double f = A[e][d] / A[d][d];
            int k;
            for (k = d; k < ND; ++k) A[e][k] -= f * A[d][k];
            q[e] -= f * q[d];
        }}
    for (d = ND - 1; d >= 0; --d) {{
        for (e = d + 1; e < ND; ++e) q[d] -= A[d][e] * q[e];
        q[d] /= A[d][d];
    }}
    if (level) {{
        q[0] = x_r[0];
        for (d = 1; d < ND; ++d) q[d] = 0.0;
    }}
    for (d = 0; d < ND; ++d) x[d] = q[d];
    for (c = 0; c < NC; ++c) x[W0 + c] = x_r[c];
    for (d = ND + NC; d < NS + ND + 1; ++d) x[d] = 0.0;    /* rates; no mid-step values */
}}

int model_outputs(double r[], const double x[], const char **why)
{{
    Geometry g;
    double c_a[NC], k_a[NC], u[NC], K[NC], C[NC], f_r[NC], F[NC], dfl[NC], dfl_dot[NC];
    double ds[NS], fa[NC], x_r[NC], v_r[NC], seat = 0.0;
    int bad = check(r, why), c, d;
    if (bad >= 0) return bad;
    geometry(r, &g);
    setting(r, c_a, k_a, u);
{road}
    for (c = 0; c < NC; ++c) {{
        K[c] = g.k_s[c] + k_a[c];
        C[c] = g.c_s[c] + c_a[c];
        f_r[c] = 0.0;
    }}
    derivative(x, K, C, f_r, u, &g, F, dfl, dfl_dot, ds);
    for (d = 0; d < ND; ++d) seat += g.seat[d] * ds[V0 + d];
    for (c = 0; c < NC; ++c) fa[c] = {f_a};
{states}
{acc}
    r[VR_a_seat] = seat;
{per_corner}
{mids}
    r[VR_a_seat_mid] = x[NS + ND];
    return -1;
}}

int model_step(const double r[], double x[], double t, double h, const char **why)
{{
    Geometry g;
    double c_a[NC], k_a[NC], u[NC], K[NC], C[NC], f_r[NC], x_r[NC], v_r[NC];
    double s0[NS], f0[NS], f1[NS], mid[NS], F[NC], dfl[NC], dd[NC], step, seat = 0.0;
    int bad = check(r, why), n, k, c, d, j;
    (void)t;
    if (bad >= 0) return bad;
    if (h <= 0.0) return -1;
    geometry(r, &g);
    setting(r, c_a, k_a, u);
{road}
    for (c = 0; c < NC; ++c) {{
        K[c] = g.k_s[c] + k_a[c];
        C[c] = g.c_s[c] + c_a[c];
        f_r[c] = g.k_t[c] * x_r[c] + g.c_t[c] * v_r[c];
    }}
    n = (int)ceil(h / MAX_INTERNAL_DT - 1e-9);
    if (n < 1) n = 1;
    step = h / n;
    for (k = 0; k < n; ++k) {{
        for (j = 0; j < NS; ++j) s0[j] = x[j];
        rk4(x, step, K, C, f_r, u, &g);
    }}
    /* The body's accelerations at the middle of the last RK4 step: the step's cubic Hermite
       interpolant 0.5*(s0 + s1) + h/8*(f(s0) - f(s1)), as the native dense samples. */
    derivative(s0, K, C, f_r, u, &g, F, dfl, dd, f0);
    derivative(x, K, C, f_r, u, &g, F, dfl, dd, f1);
    for (j = 0; j < NS; ++j) mid[j] = 0.5 * (s0[j] + x[j]) + 0.125 * step * (f0[j] - f1[j]);
    derivative(mid, K, C, f_r, u, &g, F, dfl, dd, f1);
    for (d = 0; d < ND; ++d) {{
        x[NS + d] = f1[V0 + d];
        seat += g.seat[d] * f1[V0 + d];
    }}
    x[NS + ND] = seat;
    return -1;
}}
"""


def car_plant_model(vehicle: CornerCar, identifier: str) -> FmuModel:
    """The FMU model of a half or full car (the seed's or the force actuator; linear)."""
    nc, nd = vehicle.n_corners, vehicle.geometry.n_dof
    actuator = (f"the force actuator (F_max {vehicle.force_max:g} N per corner)"
                if vehicle.force_max is not None else "the seed's (c_a, k_a) actuator per corner")
    return FmuModel(
        identifier, f"suspensionlab {vehicle.name} car",
        f"suspensionlab's {vehicle.name} car ({nd} body DOF, {nc} corners) with {actuator}: "
        "road heights and setting held over each communication step, RK4 inside; outputs "
        "the state, the body's accelerations and each corner's suspension, actuator and "
        "tyre forces.",
        tuple(_variables(vehicle)), {"model.c": _model_c(vehicle)},
        n_states=2 * (nc + nd) + nd + 1, step_size=PAPER_DT)
