"""Evaluation: protocols (paper, standard), metrics, ISO 2631 comfort, reports and figures.

Importing this package needs neither torch nor matplotlib (figures import
`plots` when written).
"""

from .comfort import COMFORT_SCALE, comfort_category, vdv, weighted_acceleration, weighted_rms
from .metrics import METRICS, PAPER_METRICS, metrics, paper_metrics, settling_times
from .protocols import PROTOCOLS, SEED_TABLE_II, Scenario, run_scenario, scenarios
from .report import format_report, format_table_ii, to_json, write_figures, write_json
from .runner import (
    Baseline,
    EvaluationResult,
    ScenarioResult,
    baseline,
    evaluate,
    evaluate_many,
)

__all__ = [
    "COMFORT_SCALE",
    "METRICS",
    "PAPER_METRICS",
    "PROTOCOLS",
    "SEED_TABLE_II",
    "Baseline",
    "EvaluationResult",
    "Scenario",
    "ScenarioResult",
    "baseline",
    "comfort_category",
    "evaluate",
    "evaluate_many",
    "format_report",
    "format_table_ii",
    "metrics",
    "paper_metrics",
    "run_scenario",
    "scenarios",
    "settling_times",
    "to_json",
    "vdv",
    "weighted_acceleration",
    "weighted_rms",
    "write_figures",
    "write_json",
]
