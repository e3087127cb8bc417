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
    "controllers": 3, "envs": 3, "export": 3,
    "agents": 4,
    "evaluation": 5,
    "sweep": 5.5,
    "commands": 6,
    "cli": 7,
    "__main__": 8,
}
"""Rank of each top-level module or subpackage of suspensionlab: actuation sits on the
vehicle (it acts on the vehicle's settings) below the closed loop that uses it; sweep trains
agents and runs evaluation, and commands drive it."""
