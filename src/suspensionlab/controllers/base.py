"""The passive suspension, and the Controller protocol every controller follows."""

from __future__ import annotations

import numpy as np

from ..rollout.protocols import Controller

__all__ = ["Controller", "Passive"]


class Passive:
    """The passive suspension: k_a = c_a = 0 (only k_b and c_b act), on every actuator.

    Parameters
    ----------
    n_actuators : int
        Action size of the vehicle (2 for the quarter car, 2 per corner for a car).
    """

    name = "passive"
    observation = "paper"
    stateless = True
    """No memory between steps, no coupling between cars (`rollout.protocols`)."""

    def __init__(self, n_actuators: int = 2) -> None:
        self.n_actuators = int(n_actuators)

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        """Stateless: nothing to clear."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros((obs.shape[0], self.n_actuators))
