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

from ..common.validation import InputError
from . import observations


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


def check_fits(controller: Controller, model, n: int = 1, probe: bool = True) -> None:
    """Refuse, in one line and before any simulation, a controller that does not fit the
    vehicle `model`: one made for another vehicle (its ``vehicle`` attribute), an
    observation set the vehicle cannot give, or (with `probe`) actions of another size
    than the vehicle's ``n_actuators``, probed on n zero observations after ``reset(n)``
    (n: the batch the controller will drive; the simulation resets it again). `simulate`
    checks without the probe and checks its first action instead (`check_action`): no
    extra call of the controller."""
    name, car = _names(controller, model)
    made_for = getattr(controller, "vehicle", None)
    if isinstance(made_for, str) and made_for != model.name:
        per_corner = (made_for == "quarter"
                      and getattr(controller, "observation", None) in observations.PER_CORNER_SETS)
        hint = f"; or run it on each corner: per-corner:{name}" if per_corner else ""
        raise InputError(f"controller {name!r} is made for the {made_for} car, not {car} "
                         f"(train or load one for the {model.name} car{hint})")
    observation = getattr(controller, "observation", None)
    try:
        d = observations.dimension(observation, model.n_states, model.n_corners)
    except (InputError, TypeError, ValueError) as e:
        raise InputError(f"controller {name!r} on {car}: observation {observation!r}: "
                         f"{e}") from None
    if not probe:
        return
    obs = np.zeros((n, d))
    try:
        controller.reset(n)
        action = controller.act(obs)
    except InputError:
        raise
    except Exception as e:                   # noqa: BLE001  (any failure: the fit is wrong)
        raise InputError(f"controller {name!r} does not fit {car}: on its observation "
                         f"{observation!r} ({d} values) it fails with "
                         f"{type(e).__name__}: {e}") from None
    check_action(controller, model, obs, action)


def check_action(controller: Controller, model, obs: np.ndarray, action) -> np.ndarray:
    """The controller's action for `obs` as an (n, n_actuators) array, or a one-line
    refusal naming the controller, the vehicle and the sizes."""
    a = np.asarray(action)
    if a.shape != (obs.shape[0], model.n_actuators):
        name, car = _names(controller, model)
        raise InputError(f"controller {name!r} does not fit {car}: it gives actions of "
                         f"shape {a.shape} for {obs.shape[0]} observations of "
                         f"{obs.shape[1]} values; {car} takes {model.n_actuators} per car")
    return a


def _names(controller: Controller, model) -> tuple[str, str]:
    return getattr(controller, "name", type(controller).__name__), f"the {model.name} car"
