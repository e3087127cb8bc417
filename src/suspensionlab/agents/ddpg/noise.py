"""Exploration noise, batched over envs, drawn from a seeded `torch.Generator`.

- `GaussianNoise`: ε ~ N(0, σ²) independently per step, env and action (the
  seed's text).
- `OUNoise`: Ornstein–Uhlenbeck, x ← x + θ(μ − x)·dt + σ·√dt·ε per env (the
  seed's authors' code used θ = 0.15, dt = 0.01).

σ follows a piecewise-constant schedule over episodes (`sigma_at`). The
exploratory action is clip(μ(s) + noise, −1, 1).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch

from ...common.validation import require
from ...roads.paper import PAPER_DT

NOISE_KINDS = ("gaussian", "ou")


def sigma_at(schedule: Sequence[tuple[int, float]], episode: int) -> float:
    """σ for a 1-based episode: the last (start, σ) with start <= episode.

    ``((1, 0.5), (100, 0.3), (200, 0.15), (500, 0.05))`` is the seed's: 0.5 for
    episodes 1–99, 0.3 from 100, 0.15 from 200, 0.05 from 500.
    """
    sigma = schedule[0][1]
    for start, value in schedule:
        if episode >= start:
            sigma = value
    return float(sigma)


def check_schedule(schedule: Sequence[tuple[int, float]]) -> None:
    """Raise unless the schedule starts at episode 1 with increasing starts and σ >= 0."""
    ok = (len(schedule) >= 1 and all(len(p) == 2 for p in schedule)
          and int(schedule[0][0]) == 1
          and all(int(a[0]) < int(b[0]) for a, b in zip(schedule[:-1], schedule[1:], strict=True))
          and all(float(s) >= 0 for _, s in schedule))
    require(ok, "noise_schedule", schedule,
            "pairs (start episode, sigma), starting at episode 1, increasing, sigma >= 0")


class GaussianNoise:
    """Independent N(0, σ²) noise of shape (n_envs, action_dim)."""

    kind = "gaussian"

    def __init__(self, n_envs: int, action_dim: int = 2) -> None:
        self.shape = (n_envs, action_dim)

    def reset(self) -> None:
        pass

    def sample(self, sigma: float, generator: torch.Generator) -> torch.Tensor:
        return sigma * torch.randn(self.shape, generator=generator)

    def state_dict(self) -> dict:
        return {"kind": self.kind}

    def load_state_dict(self, state: dict) -> None:
        require(state.get("kind") == self.kind, "noise kind", state.get("kind"), self.kind)


class OUNoise:
    """Ornstein–Uhlenbeck noise per env: x ← x + θ(μ − x)dt + σ√dt·ε, reset to μ per episode."""

    kind = "ou"

    def __init__(self, n_envs: int, action_dim: int = 2, theta: float = 0.15, dt: float = PAPER_DT,
                 mu: float = 0.0) -> None:
        self.shape = (n_envs, action_dim)
        self.theta, self.dt, self.mu = float(theta), float(dt), float(mu)
        self.x = torch.full(self.shape, self.mu)

    def reset(self) -> None:
        self.x.fill_(self.mu)

    def sample(self, sigma: float, generator: torch.Generator) -> torch.Tensor:
        eps = torch.randn(self.shape, generator=generator)
        self.x += self.theta * (self.mu - self.x) * self.dt + sigma * self.dt**0.5 * eps
        return self.x.clone()

    def state_dict(self) -> dict:
        return {"kind": self.kind, "x": self.x.clone()}

    def load_state_dict(self, state: dict) -> None:
        require(state.get("kind") == self.kind, "noise kind", state.get("kind"), self.kind)
        self.x.copy_(state["x"])


def make_noise(kind: str, n_envs: int, action_dim: int = 2, theta: float = 0.15,
               dt: float = PAPER_DT) -> GaussianNoise | OUNoise:
    """A noise process by name ("gaussian" or "ou")."""
    require(kind in NOISE_KINDS, "noise", kind, f"one of {', '.join(NOISE_KINDS)}")
    if kind == "gaussian":
        return GaussianNoise(n_envs, action_dim)
    return OUNoise(n_envs, action_dim, theta=theta, dt=dt)
