"""Agents and optimisers that need torch.

- `suspensionlab.agents.ddpg`: the seed's DDPG, its paper preset and a fast trainer;
- `suspensionlab.agents.oracle`: the oracle bound (per-road optimal actuator sequences).

Importing this package imports no torch; the subpackages that need it do.
"""

__all__ = ["ddpg", "oracle"]
