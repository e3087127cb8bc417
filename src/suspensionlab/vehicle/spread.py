"""Parameter spread: named distributions of a vehicle's parameters, drawn per episode
(domain randomisation).

Each factor is drawn independently and uniformly from a seeded Generator:

- ``payload``: sprung mass m_b·(1 + p·U(−1, 1)), p = 0.3 by name (the issue's ±30 %: an
  empty car against a full boot and passengers on a quarter body);
- ``tyre``: tyre stiffness k_w·(1 + t·U(−1, 1)), t = 0.15 by name (±15 %: inflation
  pressure, load and temperature; the issue's figure);
- ``damper-wear``: passive damping c_b·(1 − w·U(0, 1)), w = 0.4 by name (a damper that has
  lost up to 40 % of its damping; an assumed range, worn-damper studies commonly treat a
  loss of about half as the end of a damper's life).

On the half and full car (`spread_fields`) one draw per car scales the car as a whole:
the payload scales the sprung mass m_s and its pitch and roll inertias I_y, I_x by the
same factor (a payload spread like the body's own mass: the centre of gravity and the
radii of gyration unchanged; a load in the boot, which would move the centre of gravity
rearwards and add more pitch inertia, is not modelled), the tyre factor every corner's
tyre stiffness and the damper wear every corner's passive damping (one set of tyres and
dampers of one age; differences between corners are not modelled).

Names combine with "+" ("payload+tyre"); a `ParameterSpread` with explicit widths
does the rest. Every factor is drawn for every episode (three uniforms per car, in
the order payload, tyre, damper wear), whatever is switched on, so the draws of one seed
do not depend on which spreads are on.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass

import numpy as np

from ..common.validation import InputError, require


def _real(v: object) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


@dataclass(frozen=True)
class ParameterSpread:
    """Relative widths of the parameter spread; all 0 (no spread) by default."""

    payload: float = 0.0
    """Half-width p of the sprung mass: m_b·(1 + p·U(−1, 1)) [-], 0 <= p < 1."""
    tyre: float = 0.0
    """Half-width t of the tyre stiffness: k_w·(1 + t·U(−1, 1)) [-], 0 <= t < 1."""
    damper_wear: float = 0.0
    """Largest damping loss w: c_b·(1 − w·U(0, 1)) [-], 0 <= w <= 1."""

    def __post_init__(self) -> None:
        for name, hi, closed in (("payload", 1.0, False), ("tyre", 1.0, False),
                                 ("damper_wear", 1.0, True)):
            v = getattr(self, name)
            ok = _real(v) and math.isfinite(v) and v >= 0 and (v <= hi if closed else v < hi)
            require(ok, f"spread.{name}", v,
                    f"a relative width 0 <= {name} {'<=' if closed else '<'} {hi:g} "
                    "(a mass or stiffness must stay > 0)")

    @property
    def active(self) -> bool:
        """True if any width is > 0."""
        return self.payload > 0 or self.tyre > 0 or self.damper_wear > 0

    def check(self, params) -> None:
        """`InputError` naming the spread's field if an extreme draw is not a valid car
        (e.g. a worn c_b below the actuator's −c_a_min)."""
        for name, factor, names in zip(("payload", "tyre", "damper_wear"),
                                       (1 - self.payload, 1 - self.tyre, 1 - self.damper_wear),
                                       spread_fields(params), strict=True):
            try:
                _scaled(params, names, factor)
            except InputError as exc:
                field = names[0]
                raise InputError(f"spread.{name} = {getattr(self, name)!r}: its extreme draw "
                                 f"{field} = {getattr(params, field) * factor:g} is not a "
                                 f"valid car ({exc})") from None

    def factors(self, rng: np.random.Generator) -> tuple[float, float, float]:
        """One draw: the factors of (m_b, k_w, c_b), three uniforms from `rng`."""
        u = rng.random(3)
        return (1.0 + self.payload * (2.0 * u[0] - 1.0), 1.0 + self.tyre * (2.0 * u[1] - 1.0),
                1.0 - self.damper_wear * u[2])

    def draw(self, params, rng: np.random.Generator):
        """One car: `params` with the fields of `spread_fields` (the quarter car: m_b, k_w
        and c_b) scaled by `factors`."""
        changes: dict[str, float] = {}
        for names, f in zip(spread_fields(params), self.factors(rng), strict=True):
            changes.update({k: getattr(params, k) * f for k in names})
        return dataclasses.replace(params, **changes)


def spread_fields(params) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
    """The parameters each factor scales (payload, tyre, damper wear) for a vehicle's
    parameters: the quarter car's m_b, k_w, c_b; the car's sprung mass and inertias,
    tyre stiffness and passive damping per corner (module docstring)."""
    if hasattr(params, "m_b"):
        return ("m_b",), ("k_w",), ("c_b",)
    mass = ("m_s", "I_y", "I_x") if hasattr(params, "I_x") else ("m_s", "I_y")
    return mass, ("k_tf", "k_tr"), ("c_sf", "c_sr")


def _scaled(params, names: tuple[str, ...], factor: float):
    return dataclasses.replace(params, **{k: getattr(params, k) * factor for k in names})


NAMED: dict[str, ParameterSpread] = {
    "payload": ParameterSpread(payload=0.3),
    "tyre": ParameterSpread(tyre=0.15),
    "damper-wear": ParameterSpread(damper_wear=0.4),
}
"""The named spreads of the module docstring."""


def spread_from_spec(spec: str | ParameterSpread | dict | None) -> ParameterSpread | None:
    """A `ParameterSpread` from names joined by "+" ("payload+tyre"), a mapping of its
    fields, an instance, or None / "" / "none" (no spread: None)."""
    if spec is None or isinstance(spec, ParameterSpread):
        return spec if spec is None or spec.active else None
    if isinstance(spec, dict):
        names = {f.name for f in dataclasses.fields(ParameterSpread)}
        for key in spec:
            require(key in names, "spread", key, f"a field of {', '.join(sorted(names))}")
        return spread_from_spec(ParameterSpread(**spec))
    require(isinstance(spec, str), "spread", spec, "a spread name, a mapping or None")
    text = spec.strip().lower()
    if text in ("", "none"):
        return None
    widths = {"payload": 0.0, "tyre": 0.0, "damper_wear": 0.0}
    for part in text.split("+"):
        name = part.strip()
        require(name in NAMED, "spread", spec,
                f"names from {', '.join(NAMED)} joined by '+', or none")
        for key, v in dataclasses.asdict(NAMED[name]).items():
            widths[key] = max(widths[key], v)
    return ParameterSpread(**widths)
