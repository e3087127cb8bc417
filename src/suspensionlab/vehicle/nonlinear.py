"""Plant nonlinearities of a suspension corner: unilateral tyre, bump stops, progressive
spring, asymmetric damper. One frozen, validated spec; every term off by default.

The terms act on the suspension deflection d = x_b − x_w and its rate ḋ, both measured
from the static equilibrium (the state's origin), and on the tyre's dynamic force T
(positive pushes the wheel up; the static load W = (m_b + m_w)·g is balanced by gravity
at the origin)::

    F   = −(k_b + k_a)·d − (c_b + c_a)·ḋ                    the linear law (quarter_car)
        − k_3·d³                                            progressive main spring
        − (k_s·e + k_s3·e³),  e = (d − g)⁺ + (d + g)⁻       bump stops beyond ±g
        − Δc_r·ḋ⁺ − Δc_c·ḋ⁻                                 asymmetric passive damper
    T   = max(k_w(x_r − x_w) + c_w(ẋ_r − ẋ_w), −W)          unilateral tyre

with x⁺ = max(x, 0), x⁻ = min(x, 0). The damper's rebound (extension, ḋ > 0) and
compression (ḋ < 0) coefficients are c_r = c_b·2ρ/(1 + ρ) and c_c = c_b·2/(1 + ρ) for a
rebound/compression ratio ρ, so their mean stays the Table I c_b and ρ = 1 is the linear
damper; Δc_r = c_r − c_b, Δc_c = c_c − c_b. The tyre term lets the wheel leave the road
when the tyre would have to pull (total tyre force W + T < 0): in the air its force is 0,
i.e. T = −W, and it lands when W + k_w(x_r − x_w) + c_w(ẋ_r − ẋ_w) is positive again.

Typical values (sources where we have them):

- bump stops (jounce/rebound bumpers, microcellular polyurethane): engage after a few
  centimetres of free travel and stiffen progressively from about 10⁴–10⁵ N/m to several
  10⁵ N/m over their first 2–3 cm; the defaults k_s = 1e5 N/m, k_s3 = 1e9 N/m³ give 1.1 kN
  at 1 cm and 6.7 kN at 3 cm of compression (order-of-magnitude values, no single source;
  the gap is per model and off by default);
- damper rebound/compression ratio: passenger-car dampers are harder in rebound, ratios
  of roughly 2–3 being common (J. C. Dixon, *The Shock Absorber Handbook*, 2nd ed., Wiley,
  2007);
- progressive main spring: k_3 is a modelling parameter; k_3 = 2e6 N/m³ stiffens the
  Table I spring (15 kN/m) by 40 % at 5 cm of deflection (3·k_3·d² / k_b).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

import numpy as np

from ..common.validation import require

KERNEL_COLUMNS = ("k3", "gap", "k_s", "k_s3", "dc_rebound", "dc_compression", "W", "damper")
"""Columns of `Nonlinearities.kernel_row`: the terms in the kernels' form (an absent bump
stop has gap = inf, an absent lift-off W = inf, damper = 1 when ḋ = 0 is a switch)."""


def _real(v: object) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


@dataclass(frozen=True)
class Nonlinearities:
    """The nonlinear terms of a quarter car's suspension and tyre; all off by default.

    Reachable from the vehicle parameters (``QuarterCarParams.nonlinear``), so
    ``dataclasses.replace(params, nonlinear=Nonlinearities(tyre_lift_off=True))`` switches
    a term on for simulate, the envs (``EnvConfig.params``) and evaluation alike.
    """

    tyre_lift_off: bool = False
    """Unilateral tyre: the wheel leaves the road instead of the tyre pulling it down."""
    bump_stop_gap: float | None = None
    """Free suspension travel each way from the static position before a bump stop
    engages [m]; None = no bump stops."""
    bump_stop_k: float = 1.0e5
    """Linear stiffness of each bump stop once engaged [N/m]."""
    bump_stop_k3: float = 1.0e9
    """Cubic (progressive) stiffness of each bump stop [N/m³]: force k_s·e + k_s3·e³ at
    compression e of the stop."""
    spring_k3: float = 0.0
    """Cubic stiffness of the main spring [N/m³]: force k_b·d + k_3·d³; 0 = linear."""
    damper_rebound_ratio: float = 1.0
    """Rebound/compression ratio ρ of the passive damper c_b (their mean stays c_b) [-];
    1 = symmetric (linear)."""

    def __post_init__(self) -> None:
        require(isinstance(self.tyre_lift_off, (bool, np.bool_)), "tyre_lift_off",
                self.tyre_lift_off, "true or false")
        for f in fields(self):
            if f.name in ("tyre_lift_off", "bump_stop_gap"):
                continue
            v = getattr(self, f.name)
            require(_real(v) and math.isfinite(v), f.name, v, "a finite number")
        if self.bump_stop_gap is not None:
            v = self.bump_stop_gap
            require(_real(v) and math.isfinite(v) and v > 0, "bump_stop_gap", v,
                    "None (no bump stops) or a free travel > 0 [m]")
            require(self.bump_stop_k + self.bump_stop_k3 > 0, "bump_stop_k", self.bump_stop_k,
                    "> 0 (or bump_stop_k3 > 0) when bump stops are on")
        for name in ("bump_stop_k", "bump_stop_k3", "spring_k3"):
            require(getattr(self, name) >= 0, name, getattr(self, name), ">= 0")
        require(self.damper_rebound_ratio > 0, "damper_rebound_ratio",
                self.damper_rebound_ratio, "a ratio > 0 (1 = symmetric)")

    @property
    def active(self) -> bool:
        """True if any term is on (the kernels then take the nonlinear path)."""
        return (bool(self.tyre_lift_off) or self.bump_stop_gap is not None
                or self.spring_k3 != 0 or self.damper_rebound_ratio != 1)

    def damping(self, c_b: float) -> tuple[float, float]:
        """(rebound, compression) coefficients of a passive damper c_b [N·s/m]."""
        r = float(self.damper_rebound_ratio)
        return c_b * 2.0 * r / (1.0 + r), c_b * 2.0 / (1.0 + r)

    def kernel_row(self, c_b: float, static_load: float) -> np.ndarray:
        """The terms in `KERNEL_COLUMNS` order for a corner with passive damping c_b
        [N·s/m] and static tyre load W [N], shape (8,)."""
        c_r, c_c = self.damping(c_b)
        asym = self.damper_rebound_ratio != 1
        gap = math.inf if self.bump_stop_gap is None else float(self.bump_stop_gap)
        return np.array([self.spring_k3, gap, self.bump_stop_k, self.bump_stop_k3,
                         c_r - c_b if asym else 0.0, c_c - c_b if asym else 0.0,
                         float(static_load) if self.tyre_lift_off else math.inf,
                         1.0 if asym else 0.0])


OFF = Nonlinearities()
"""Every term off: the seed's linear plant."""

STOPS_AND_LIFT_OFF = Nonlinearities(tyre_lift_off=True, bump_stop_gap=0.08)
"""Unilateral tyre and bump stops 8 cm either side of the static position (the default
stop stiffness): the robustness protocol's "nonlinear plant" condition."""


def suspension_extra(d, d_dot, nl):
    """The nonlinear part of the suspension force on the body [N] (`KERNEL_COLUMNS` row nl).

    Spring, bump stops and damper asymmetry of the module docstring; exactly 0 for an
    all-off row. Floats (numba) or numpy arrays.
    """
    e = np.maximum(d - nl[1], 0.0) + np.minimum(d + nl[1], 0.0)
    return (-(nl[0] * d * d * d) - (nl[2] * e + nl[3] * e * e * e)
            - (nl[4] * np.maximum(d_dot, 0.0) + nl[5] * np.minimum(d_dot, 0.0)))


def tyre_contact(t_dyn, nl):
    """The tyre's dynamic force with the unilateral tyre: max(T, −W) [N] (W = inf: T)."""
    return np.maximum(t_dyn, -nl[6])
