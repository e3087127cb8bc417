"""The Controller protocol: everything that acts (passive, classic laws, learned policies).

It lives with the rollout core, which calls controllers; the laws in `controllers` sit above.

Batched: a controller drives n cars at once. It declares the observation set
it needs (see `suspensionlab.rollout.observations`), is reset for n cars, and maps an
observation batch to normalized actions in [−1, 1]^A, A = the vehicle's
``n_actuators`` (the quarter car: a0 → c_a, a1 → k_a, see
`suspensionlab.vehicle.action_to_actuator`).

Optional: ``stateless = True`` promises that row i of ``act(obs)`` depends on row i of
``obs`` alone and that ``reset`` keeps nothing and draws nothing from its rng, so that one
instance may drive several batches side by side (`evaluation.protocols.run_scenarios`).
A controller without the attribute is taken to have memory.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Controller(Protocol):
    """One interface for every controller; `simulate` and `evaluate` take any of them."""

    name: str
    """Label in tables and figures."""
    observation: str
    """Observation set it needs: "paper" (the seed's 6 velocities), "state", "extended", ..."""

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        """Prepare for n cars (clear any internal memory); rng for stochastic controllers."""
        ...

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Observations (n, d) → normalized actions (n, A) in [−1, 1]."""
        ...
