"""Every name `registry.make_controller` accepts, as plain constants.

The command line lists them (``compare --controllers``) while building its parser; here
they import nothing (the registry imports every law, and with them numba and scipy).
`registry` and `policy` use and re-export them; a test pins the registry's tables to them.
"""

from __future__ import annotations

CLASSIC_NAMES: tuple[str, ...] = ("passive", "skyhook-onoff", "skyhook", "skyhook-stiffness",
                                  "groundhook", "hybrid", "add", "add-stiffness", "sh-add",
                                  "lqr")
"""Names of passive and the classic laws."""
PREVIEW_NAMES: tuple[str, ...] = ("preview-lqr", "mpc")
"""Names of the quarter car's road-preview laws (preview LQR, MPC)."""
CAR_NAMES: tuple[str, ...] = ("modal-skyhook",)
"""Laws of a car's body modes, for the half and full car only (`modal_skyhook`)."""
PRETRAINED_NAME = "pretrained"
"""`policy.load_policy("pretrained")` loads the shipped policy, pretrained.safetensors."""
PRETRAINED_PREVIEW_NAME = "pretrained-preview"
"""`policy.load_policy("pretrained-preview")` loads the shipped road-preview policy,
pretrained-preview.safetensors (its provenance in "pretrained-preview.json")."""
PRETRAINED_FULL_NAME = "pretrained-full"
"""`policy.load_policy("pretrained-full")` loads the shipped full-car policy (causal, the
seed's actuator per corner), pretrained-full.safetensors (its provenance in
"pretrained-full.json")."""
PRETRAINED_HALF_NAME = "pretrained-half"
"""`policy.load_policy("pretrained-half")` loads the shipped half-car policy (causal, the
seed's actuator per axle), pretrained-half.safetensors (its provenance in
"pretrained-half.json")."""
SHIPPED_NAMES = (PRETRAINED_NAME, PRETRAINED_PREVIEW_NAME, PRETRAINED_HALF_NAME,
                 PRETRAINED_FULL_NAME)
"""Names of the shipped policies."""
CONTROLLER_NAMES: tuple[str, ...] = (*CLASSIC_NAMES, *PREVIEW_NAMES, *CAR_NAMES, *SHIPPED_NAMES)
"""Every name `make_controller` accepts besides a policy file path."""
POLICY_SUFFIXES = (".safetensors", ".pt", ".pth")
"""File suffixes read as policy files."""
PER_CORNER_PREFIX = "per-corner:"
"""``per-corner:P``: the quarter-car policy P on each corner of a car (`PerCorner`)."""
