"""The APG actor: a fixed linear input map, then a ReLU MLP with a tanh output.

The input map z = T·obs turns the observation into O(1) features the MLP trains on. For
the ``state`` kinds (state [x_b, x_w, ẋ_b, ẋ_w], x_r, ẋ_r, preview p_j) it forms what the
forces depend on, which the absolute heights hide: the deflection x_b − x_w and the tyre
deflection x_w − x_r (each scaled), the scaled velocities and preview samples; for the
``paper`` kinds it is a diagonal scale. Exported (`to_policy`), the map is folded into the
first layer (W₁·T), so the policy file is a plain `MLPPolicy` on the raw observation, read
by `evaluate`, `compare` and `export` like any other.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

from ...controllers.policy import MLPPolicy
from ...rollout import observations


def input_map(observation: str, scales: Sequence[float]) -> np.ndarray:
    """T (features, d) of an observation set; `scales` as `APGConfig.scales`."""
    kind, n_ahead = observations.parse(observation)
    s_d, s_t, s_vb, s_vw, s_vr, s_p = scales
    lay = observations.layout(observation)
    d = observations.dimension(observation)
    if kind in ("state", "state-preview"):
        x_b, x_w, v_b, v_w = range(lay["state"].start, lay["state"].stop)
        x_r, v_r = lay["x_r"].start, lay["v_r"].start
        T = np.zeros((5 + n_ahead, d))
        T[0, x_b], T[0, x_w] = s_d, -s_d               # x_b − x_w
        T[1, x_w], T[1, x_r] = s_t, -s_t               # x_w − x_r
        T[2, v_b], T[3, v_w], T[4, v_r] = s_vb, s_vw, s_vr   # ẋ_b, ẋ_w, ẋ_r
    else:
        T = np.zeros((d, d))
        for block, scale in zip(observations.PAPER_BLOCKS, (s_vb, s_vw, s_vr) * 2,
                                strict=True):
            T[lay[block].start, lay[block].start] = scale
    if n_ahead:
        for j, col in enumerate(range(lay["preview"].start, lay["preview"].stop)):
            T[T.shape[0] - n_ahead + j, col] = s_p
    return T


class PreviewActor(nn.Module):
    """obs (n, d) → action (n, 2) in (−1, 1): tanh(MLP(T·obs)), float64.

    Parameters
    ----------
    observation : str
    hidden : sequence of int
    scales : sequence of float
        The input map's scales (`input_map`).
    generator : torch.Generator
        Source of the initial weights (PyTorch's default uniform bounds).
    init_gain : float
        Scale of the output layer's initial weights (bias 0): near passive at the start.
    """

    def __init__(self, observation: str, hidden: Sequence[int], scales: Sequence[float],
                 generator: torch.Generator, init_gain: float = 0.1) -> None:
        super().__init__()
        T = torch.tensor(input_map(observation, scales), dtype=torch.float64)
        self.register_buffer("T", T)
        self.observation = observation
        sizes = [T.shape[0], *hidden, 2]
        layers: list[nn.Module] = []
        for i in range(len(sizes) - 1):
            layers.append(nn.Linear(sizes[i], sizes[i + 1], dtype=torch.float64))
            layers.append(nn.ReLU() if i < len(sizes) - 2 else nn.Tanh())
        self.net = nn.Sequential(*layers)
        with torch.no_grad():
            for layer in self.linears():
                bound = 1.0 / math.sqrt(layer.in_features)
                layer.weight.uniform_(-bound, bound, generator=generator)
                layer.bias.uniform_(-bound, bound, generator=generator)
            last = self.linears()[-1]
            last.weight.mul_(init_gain)
            last.bias.zero_()

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs @ self.T.T)

    def linears(self) -> list[nn.Linear]:
        """The Linear layers, input first."""
        return [m for m in self.net if isinstance(m, nn.Linear)]

    def to_policy(self, name: str = "apg") -> MLPPolicy:
        """The actor as a numpy `MLPPolicy` on the raw observation (W₁·T folded in)."""
        lin = self.linears()
        weights = [layer.weight.detach().cpu().numpy().astype(np.float64) for layer in lin]
        biases = [layer.bias.detach().cpu().numpy().astype(np.float64) for layer in lin]
        weights[0] = weights[0] @ self.T.cpu().numpy()
        return MLPPolicy(weights, biases, observation=self.observation, name=name)
