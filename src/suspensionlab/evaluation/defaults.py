"""The protocols' names and sizes and the comparison's defaults, as plain constants.

The command line shows them (choices, defaults in ``--help``) before anything is computed;
here they import nothing, so building the parser imports no part of the evaluation
(`protocols` imports the closed loop, and with it numba). `protocols` and `compare` use
and re-export them.
"""

from __future__ import annotations

PROTOCOLS = ("paper", "standard")
"""Names accepted by `protocols.scenarios`."""
ALL_PROTOCOLS = (*PROTOCOLS, "robustness")
"""What `evaluate` and `compare` accept: the scenario protocols and the robustness grid over
its own road set (`protocols.robustness_scenarios`, `evaluation.robustness`)."""
DEFAULT_K = {"paper": 50, "standard": 20, "robustness": 10}
"""Runs per scenario of each protocol (the seed's K = 50)."""
MAX_K = 1000
"""Largest K: seed offsets of scenarios are 1000 apart, so their roads never share a seed."""

DEFAULT_ORACLE_OBJECTIVES = ("v_b", "a_b")
"""Objectives of the rows that ``oracle`` expands to (`compare`)."""
DEFAULT_FIGURE_SCENARIOS = {"paper": ("hump", "multihump", "iso_E"),
                            "standard": ("iso_B@20", "iso_D@20", "hump@5")}
"""Scenarios drawn in the trade-off figure unless chosen (`compare`)."""
