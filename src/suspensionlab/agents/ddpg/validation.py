"""Model selection and the quick paper-protocol check, on fixed road sets (numpy only).

A policy is scored against the passive suspension on the same roads: Δv and
Δa are the % changes of mean |ẋ_b| and mean |ẍ_b|, pooled over all samples
of all roads (the seed's "overall" metric; negative is better); "seat" is the % change of
the seat's weighted acceleration (√(a_wz² + (0.4·a_wθ)² + (0.63·a_wφ)²) of the RMS Wk
vertical seat and We pitch and roll accelerations at the control instants; the quarter
car's Wk RMS of ẍ_b) and "deflection" that of the RMS suspension deflection over all
corners. The roads are
those the env draws from ``numpy.random.default_rng(seed)`` for each seed of
`seeds.validation_seeds` (model selection) or `seeds.evaluation_seeds`
(reporting), so they are disjoint from each other and from training.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...common.numbers import percent_change
from ...controllers.base import Controller, Passive
from ...envs.episode_roads import draw_episodes
from ...roads.paper import SEED_TABLE_II
from ...rollout.iso2631 import PITCH_FACTOR, ROLL_FACTOR, we_response, wk_weight
from ...rollout.simulate import simulate

PAPER_CLAIMS = {"velocity": SEED_TABLE_II["iso_E"]["mean_abs_v_b"],
                "acceleration": SEED_TABLE_II["iso_E"]["mean_abs_a_b"]}
"""The seed's Table II, ISO E: % change of mean |ẋ_b| and mean |ẍ_b| against passive."""


@dataclass(frozen=True)
class RoadSet:
    """Roads, speeds and the passive reference of one fixed set."""

    roads: list
    """RoadProfile per run."""
    speeds: np.ndarray
    """Speed per road [m/s]."""
    env_config: object
    """The `envs.EnvConfig` the roads were drawn for (dt, steps, substeps, params)."""
    passive_v: float
    """Passive mean |ẋ_b| [m/s]."""
    passive_a: float
    """Passive mean |ẍ_b| [m/s²]."""
    passive_seat: float = 1.0
    """Passive seat a_w (`seat_aw`) [m/s²]."""
    passive_deflection: float = 1.0
    """Passive RMS deflection over all corners [m]."""

    def run(self, controller: Controller):
        """Simulate `controller` on every road of the set (one batch)."""
        c = self.env_config
        return simulate(c.vehicle, self.roads, controller, dt=c.dt,
                        steps=c.max_steps, speed=list(self.speeds), substeps=c.substeps)

    def metrics(self, controller: Controller) -> dict[str, float]:
        """{"velocity": Δv %, "acceleration": Δa %} of `controller` against passive."""
        rec = self.run(controller)
        return {"velocity": percent_change(float(np.abs(rec.v_b).mean()), self.passive_v),
                "acceleration": percent_change(float(np.abs(rec.a_b).mean()), self.passive_a),
                "seat": percent_change(seat_aw(rec), self.passive_seat),
                "deflection": percent_change(rms_deflection(rec), self.passive_deflection)}


def seat_aw(record) -> float:
    """The seat's weighted acceleration of a record at the control instants [m/s²] (module
    docstring): Wk on ``a_seat`` (ẍ_b without one), We on ``a_pitch`` and ``a_roll`` if
    present, combined with the ISO 2631-1 axis factors."""
    fs = 1.0 / record.dt
    sig = record.signals
    total = 0.0
    for key, factor, response in (("a_seat", 1.0, None), ("a_pitch", PITCH_FACTOR, we_response),
                                  ("a_roll", ROLL_FACTOR, we_response)):
        a = sig.get(key, sig["a_b"] if key == "a_seat" else None)
        if a is not None:
            total += factor**2 * float(np.mean(wk_weight(a, fs, axis=1, response=response)**2))
    return float(np.sqrt(total))


def rms_deflection(record) -> float:
    """RMS suspension deflection over every sample and corner of a record [m]."""
    return float(np.sqrt(np.mean(np.asarray(record.deflection) ** 2)))


def road_set(env_config, seeds: Sequence[int]) -> RoadSet:
    """The roads an env with `env_config` draws first from ``default_rng(seed)``, per seed."""
    rngs = [np.random.default_rng(int(s)) for s in seeds]
    roads, speeds = draw_episodes(env_config, rngs)
    base = RoadSet(roads, np.asarray(speeds, dtype=np.float64), env_config, 1.0, 1.0)
    rec = base.run(Passive(env_config.vehicle.n_actuators))
    return RoadSet(roads, base.speeds, env_config, float(np.abs(rec.v_b).mean()),
                   float(np.abs(rec.a_b).mean()), seat_aw(rec), rms_deflection(rec))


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
