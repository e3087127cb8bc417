"""The seed's time and space grid as plain constants (no imports).

`paper` builds the seed's roads on this grid and re-exports it; the command line reads
``PAPER_DT`` while building its parser, without importing numpy for it.
"""

from __future__ import annotations

PAPER_DX = 0.01
"""Spatial step [m]."""
PAPER_DT = 0.01
"""Control step [s]."""
PAPER_STEPS = 1000
"""Steps per episode."""
PAPER_SPEED = PAPER_DX / PAPER_DT
"""Implied vehicle speed [m/s] (one road sample per control step)."""
