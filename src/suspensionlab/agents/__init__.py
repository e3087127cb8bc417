"""Learning agents (torch). `suspensionlab.agents.ddpg`: the seed's DDPG and a fast trainer.

Importing this package imports no torch; the submodules that need it do.
"""

__all__ = ["ddpg"]
