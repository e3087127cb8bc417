"""Evaluation: protocols (paper, standard), metrics, ISO 2631 comfort, reports and figures.

Importing this package imports nothing heavy: each name is imported on first use (numba
with the closed loop; never torch; matplotlib only when a figure is written, `plots`).
"""

from ..common.lazy import lazy_exports

_PUBLIC: dict[str, str] = {
    **dict.fromkeys(("COMFORT_SCALE", "comfort_category", "vdv", "weighted_acceleration",
                     "weighted_rms"), "comfort"),
    **dict.fromkeys(("METRICS", "PAPER_METRICS", "metrics", "paper_metrics",
                     "settling_times"), "metrics"),
    **dict.fromkeys(("PROTOCOLS", "SEED_TABLE_II", "Scenario", "run_scenario", "scenarios"),
                    "protocols"),
    **dict.fromkeys(("format_report", "format_table_ii", "to_json", "write_figures",
                     "write_json"), "report"),
    **dict.fromkeys(("Baseline", "EvaluationResult", "ScenarioResult", "baseline", "evaluate",
                     "evaluate_many"), "runner"),
}
"""Public name → the module of this package that defines it, imported on first use."""

__getattr__, __dir__ = lazy_exports(__name__, _PUBLIC)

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
