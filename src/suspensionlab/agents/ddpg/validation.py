"""Model selection and the quick paper-protocol check, on fixed road sets (numpy only).

A policy is scored against the passive suspension on the same roads with the one metrics
module, `evaluation.metrics`: each validation value is the % change (negative is better)
of one of its metrics (`VALIDATION_METRICS`), pooled over every sample of every road.

================  =========================  ===============================================
value             metric                     what it is
================  =========================  ===============================================
``velocity``      ``mean_abs_v_b``           mean |ẋ_b| (the seed's "overall")
``acceleration``  ``sampled_mean_abs_a_b``   mean |ẍ_b|, seed-sampled: like for like with
                                             the seed's ISO E claim (`PAPER_CLAIMS`)
``seat``          ``vibration_total_value``  the seat's a_w in true time, √(a_wz² +
                                             (0.4·a_wθ)² + (0.63·a_wφ)²) of the RMS Wk seat
                                             vertical and We pitch and roll (the quarter
                                             car's: the Wk RMS of ẍ_b)
``deflection``    ``rms_deflection``         RMS suspension deflection over all corners
================  =========================  ===============================================

The roads are those the env draws from ``numpy.random.default_rng(seed)`` for each seed of
`seeds.validation_seeds` (model selection) or `seeds.evaluation_seeds` (reporting), so they
are disjoint from each other and from training.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...common.numbers import percent_change
from ...controllers.base import Controller, Passive
from ...envs.episode_roads import draw_episodes
from ...evaluation.metrics import metrics as record_metrics
from ...roads.paper import SEED_TABLE_II
from ...rollout.simulate import simulate

PAPER_CLAIMS = {"velocity": SEED_TABLE_II["iso_E"]["mean_abs_v_b"],
                "acceleration": SEED_TABLE_II["iso_E"]["mean_abs_a_b"]}
"""The seed's Table II, ISO E: % change of mean |ẋ_b| and mean |ẍ_b| against passive."""

VALIDATION_METRICS = {"velocity": "mean_abs_v_b", "acceleration": "sampled_mean_abs_a_b",
                      "seat": "vibration_total_value", "deflection": "rms_deflection"}
"""Each validation value → the `evaluation.metrics` metric whose % change it is."""


@dataclass(frozen=True)
class RoadSet:
    """Roads, speeds and the passive reference of one fixed set."""

    roads: list
    """RoadProfile per run."""
    speeds: np.ndarray
    """Speed per road [m/s]."""
    env_config: object
    """The `envs.EnvConfig` the roads were drawn for (dt, steps, substeps, params)."""
    passive: dict[str, float]
    """Passive's value of each `VALIDATION_METRICS` metric (`evaluation.metrics`)."""

    def run(self, controller: Controller):
        """Simulate `controller` on every road of the set (one batch)."""
        c = self.env_config
        return simulate(c.vehicle, self.roads, controller, dt=c.dt,
                        steps=c.max_steps, speed=list(self.speeds), substeps=c.substeps)

    def metrics(self, controller: Controller) -> dict[str, float]:
        """% change of each `VALIDATION_METRICS` metric of `controller` against passive,
        {"velocity", "acceleration", "seat", "deflection"}."""
        values = _values(self.run(controller), self.env_config.vehicle)
        return {k: percent_change(values[m], self.passive[m])
                for k, m in VALIDATION_METRICS.items()}


def _values(record, vehicle) -> dict[str, float]:
    """The `VALIDATION_METRICS` metrics of a record (`evaluation.metrics.metrics`)."""
    values = record_metrics(record, vehicle)
    return {m: values[m] for m in VALIDATION_METRICS.values()}


def road_set(env_config, seeds: Sequence[int]) -> RoadSet:
    """The roads an env with `env_config` draws first from ``default_rng(seed)``, per seed."""
    rngs = [np.random.default_rng(int(s)) for s in seeds]
    roads, speeds = draw_episodes(env_config, rngs)
    base = RoadSet(roads, np.asarray(speeds, dtype=np.float64), env_config, {})
    passive = base.run(Passive(env_config.vehicle.n_actuators))
    return RoadSet(roads, base.speeds, env_config, _values(passive, env_config.vehicle))


def score(metrics: dict[str, float], select_on: str) -> float:
    """Higher is better. "velocity": −Δv. "claims": min(Δv/−43.58, Δa/−17.22), >= 1 when
    both of the seed's ISO E claims are met. "comfort": −Δseat − max(0, Δdeflection), the
    seat's comfort at no more travel than passive."""
    if select_on == "velocity":
        return -metrics["velocity"]
    if select_on == "comfort":
        return -metrics["seat"] - max(0.0, metrics["deflection"])
    return min(metrics["velocity"] / PAPER_CLAIMS["velocity"],
               metrics["acceleration"] / PAPER_CLAIMS["acceleration"])
