"""A controller with its preview sensor: what it sees of the road ahead, with errors.

`simulate` (hence `evaluate`, `compare` and the CLI) reads a controller's ``preview``
attribute (an `actuation.PreviewModel`) when its observation has a preview; `with_preview`
attaches one without touching the controller. The metrics use the true road.
"""

from __future__ import annotations

import numpy as np

from ..actuation.preview import PreviewModel
from ..common.validation import require
from ..rollout import observations


class WithPreview:
    """`controller` acting on the preview `preview` (the rest delegated to it)."""

    def __init__(self, controller, preview: PreviewModel) -> None:
        kind, n_ahead = observations.parse(controller.observation)
        require(n_ahead > 0, "preview", preview,
                f"used only by a controller with a preview observation: "
                f"{getattr(controller, 'name', controller)!r} observes "
                f"{controller.observation!r}")
        require(kind != "state-preview" or preview.on_grid, "preview", preview,
                "the time basis, one control step apart, for the model-based preview laws "
                "(preview-lqr, mpc read sample j as x_r(t + j·dt))")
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


def with_preview(controller, preview: PreviewModel | None):
    """`controller` with the preview sensor `preview`; itself if None or if it observes no
    preview (a causal law ignores the sensor)."""
    if preview is None or observations.preview_length(controller.observation) == 0:
        return controller
    return WithPreview(controller, preview)
