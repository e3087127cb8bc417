"""A controller with its preview sensor: what it sees of the road ahead, with errors.

`simulate` (hence `evaluate`, `compare` and the CLI) reads a controller's ``preview``
attribute (an `actuation.PreviewModel`) when its observation has a preview; `with_preview`
attaches one without touching the controller. The metrics use the true road.
"""

from __future__ import annotations

import sys

import numpy as np

from ..actuation.preview import PreviewModel
from ..common.validation import InputError, require
from ..rollout import observations


class WithPreview:
    """`controller` acting on the preview `preview` (the rest delegated to it)."""

    def __init__(self, controller, preview: PreviewModel) -> None:
        kind, n_ahead = observations.parse(controller.observation)
        require(n_ahead > 0, "preview", preview,
                f"used only by a controller with a preview observation: "
                f"{getattr(controller, 'name', controller)!r} observes "
                f"{controller.observation!r}")
        if kind == "state-preview" and not preview.on_grid:
            given = (f"--preview-basis {preview.basis}" if preview.basis != "time" else
                     f"--preview-spacing {preview.spacing:g}")
            raise InputError(f"{given}: {getattr(controller, 'name', controller)!r} needs the "
                             "time basis with the default spacing (one control step): the "
                             "model-based preview laws (preview-lqr, mpc) read sample j as "
                             "x_r(t + j·dt)")
        self.controller = controller
        self.preview = preview
        """The preview sensor (`actuation.PreviewModel`)."""
        self.observation = controller.observation
        self.name = getattr(controller, "name", type(controller).__name__)

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        self.controller.reset(n, rng)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.controller.act(obs)

    def __getattr__(self, name: str):
        return getattr(self.__dict__["controller"], name)


UNUSED_PREVIEW = ("NOTICE: the --preview-* options have no effect here: {what} observes no "
                  "preview (preview-lqr, mpc and preview policies do)")
"""The warning when a preview sensor is given to controllers that cannot use it."""


def note_unused_preview(preview: PreviewModel | None, controllers, what: str) -> bool:
    """Warn once on stderr if `preview` reaches none of `controllers` (none observes a
    preview); True if it was warned."""
    if preview is None or any(observations.preview_length(c.observation)
                              for c in controllers):
        return False
    print(UNUSED_PREVIEW.format(what=what), file=sys.stderr)
    return True


def with_preview(controller, preview: PreviewModel | None):
    """`controller` with the preview sensor `preview`; itself if None or if it observes no
    preview (a causal law ignores the sensor)."""
    if preview is None or observations.preview_length(controller.observation) == 0:
        return controller
    return WithPreview(controller, preview)
