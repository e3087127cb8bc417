"""Controllers behind one batched protocol: passive, classic laws, learned policies.

Each name is imported on first use, so that the names of `names` cost nothing.
"""

from ..common.lazy import lazy_exports

_PUBLIC: dict[str, str] = {
    **dict.fromkeys(("FeedbackLaw", "achievable_force_range", "damping_for_force",
                     "realise_force"), "actuator"),
    **dict.fromkeys(("ADD", "SkyhookADD"), "add"),
    **dict.fromkeys(("Controller", "Passive"), "base"),
    **dict.fromkeys(("Groundhook", "Hybrid"), "groundhook"),
    **dict.fromkeys(("ClippedLQR", "lqr_gain", "relative_state_space"), "lqr"),
    **dict.fromkeys(("MPC", "CarMPC"), "mpc"),
    "CarLQR": "car_lqr",
    "CarPreviewLQR": "car_preview_lqr",
    "ReplayController": "oracle",
    "PreviewLQR": "preview_lqr",
    **dict.fromkeys(("CLASSIC_NAMES", "CONTROLLER_NAMES", "PREVIEW_NAMES"), "names"),
    "make_controller": "registry",
    "SB3Policy": "sb3",
    **dict.fromkeys(("Skyhook", "SkyhookOnOff", "SkyhookStiffness"), "skyhook"),
    "TUNED_GAINS": "tuned",
}
"""Public name → the module of this package that defines it, imported on first use."""

__getattr__, __dir__ = lazy_exports(__name__, _PUBLIC)

__all__ = [
    "ADD",
    "CLASSIC_NAMES",
    "CONTROLLER_NAMES",
    "MPC",
    "PREVIEW_NAMES",
    "TUNED_GAINS",
    "CarLQR",
    "CarMPC",
    "CarPreviewLQR",
    "ClippedLQR",
    "Controller",
    "FeedbackLaw",
    "Groundhook",
    "Hybrid",
    "Passive",
    "PreviewLQR",
    "ReplayController",
    "SB3Policy",
    "Skyhook",
    "SkyhookADD",
    "SkyhookOnOff",
    "SkyhookStiffness",
    "achievable_force_range",
    "damping_for_force",
    "lqr_gain",
    "make_controller",
    "realise_force",
    "relative_state_space",
]
