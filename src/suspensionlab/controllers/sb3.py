"""Adapter: any model with an SB3-style ``predict`` behind the Controller protocol."""

from __future__ import annotations

import numpy as np

from ..common.validation import InputError
from ..rollout import observations


class SB3Policy:
    """Wraps an object with ``predict(obs, deterministic=True) -> (actions, state)``.

    Stable-Baselines3 models (DDPG, TD3, SAC, PPO …) trained on one of this
    package's observation sets fit directly. The model is queried on the whole
    batch at once (float32 observations, shape (n, d)); its actions, as many per car as
    the model's action space holds (2 on the quarter car, 2 per corner on a car, 1 per
    corner with the force actuator), are clipped to [−1, 1].

    Parameters
    ----------
    model : object
        Anything with a ``predict`` method as above.
    observation : str
        Observation set the model was trained on (`suspensionlab.rollout.observations`).
    name : str
        Label in tables and figures.
    """

    def __init__(self, model: object, observation: str = "paper", name: str = "sb3") -> None:
        if not callable(getattr(model, "predict", None)):
            raise InputError(f"SB3Policy model = {type(model).__name__}: must have a "
                             "predict(obs, deterministic=True) method")
        observations.parse(observation)
        self.model = model
        self.observation = observation
        self.name = name
        space = getattr(model, "action_space", None)
        shape = getattr(space, "shape", None)
        self.n_actions = int(np.prod(shape)) if shape else None
        """Action size from the model's action space (an SB3 model has one); None: the
        model's output decides, one row per observation."""

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        """Deterministic and memoryless: nothing to clear."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        out = self.model.predict(obs, deterministic=True)
        actions = out[0] if isinstance(out, tuple) else out
        a = np.asarray(actions, dtype=np.float64).reshape(obs.shape[0], self.n_actions or -1)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"SB3Policy {self.name!r}: the model returned non-finite actions")
        return np.clip(a, -1.0, 1.0)
