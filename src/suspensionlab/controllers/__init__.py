"""Controllers behind one batched protocol: passive, classic laws, learned policies."""

from .base import Controller, Passive

__all__ = ["Controller", "Passive"]
