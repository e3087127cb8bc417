"""The layers of the package: which top-level module or subpackage may import which.

A module may import its own layer or a lower one, never a higher one (lazy imports
included): `tests/test_layering.py` checks every import against `LAYERS`, and the docs'
package layout and layer list (`docs/hooks/reference.py`) are generated from it.
"""

from __future__ import annotations

LAYERS: dict[str, float] = {
    "common": 0, "_version": 0, "_layers": 0,
    "vehicle": 1, "roads": 1,
    "actuation": 1.5,
    "rollout": 2,
    "evaluation.metrics": 2.5, "evaluation.comfort": 2.5,
    "controllers": 3, "envs": 3, "export": 3,
    "agents": 4,
    "evaluation": 5,
    "sweep": 5.5,
    "commands": 6,
    "cli": 7,
    "__main__": 8,
}
"""Rank of each top-level module or subpackage of suspensionlab, and of the modules ranked
apart from their package (a dotted name; the longest name that prefixes a module's wins):
actuation sits on the vehicle (it acts on the vehicle's settings) below the closed loop that
uses it; the metrics of a record and their ISO 2631 comfort weighting sit on the closed loop,
below the trainers that select with them, in the evaluation package that reports them;
sweep trains agents and runs evaluation, and commands drive it."""


def layer_of(module: str) -> str | None:
    """The `LAYERS` key of a dotted module name under suspensionlab ("suspensionlab.x.y"),
    "" for the package root, None outside the package."""
    parts = module.split(".")
    if parts[0] != "suspensionlab":
        return None
    for n in range(len(parts) - 1, 1, -1):
        name = ".".join(parts[1:n + 1])
        if name in LAYERS:
            return name
    return parts[1] if len(parts) > 1 else ""
