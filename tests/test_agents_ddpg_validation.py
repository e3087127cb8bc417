"""The DDPG trainer selects with the numbers `evaluate` reports: for one actor on the trainer's
validation roads, each validation value is `evaluate`'s % change of its metric
(`validation.VALIDATION_METRICS`) on a scenario of the same roads, and the trainer's score
is the score of those changes, to 1e-9 (the same arithmetic on the same samples: only the
batching of the two simulations differs)."""

from __future__ import annotations

import numpy as np
import pytest

from suspensionlab.agents.ddpg.presets import SELECTIONS, preset
from suspensionlab.agents.ddpg.trainer import Trainer
from suspensionlab.agents.ddpg.validation import VALIDATION_METRICS, score
from suspensionlab.evaluation.metrics import METRICS
from suspensionlab.evaluation.protocols import Scenario
from suspensionlab.evaluation.runner import baseline, evaluate

TOL = 1e-9
"""Absolute tolerance on a % change and on a score."""
SELECTED_ON = {"velocity": "mean_abs_v_b", "acceleration": "sampled_mean_abs_a_b",
               "seat": "vibration_total_value", "deflection": "rms_deflection"}
"""What each validation value is: the seed's overall mean |ẋ_b|, its seed-sampled mean |ẍ_b|
(like for like with its ISO E claim), the seat's true-time a_w, the RMS deflection."""


def _evaluated(trainer: Trainer, policy) -> dict[str, float]:
    """`evaluate`'s % change of every metric for `policy` on the trainer's validation roads."""
    v, c = trainer.validation, trainer.env_config
    assert np.all(v.speeds == v.speeds[0])           # one speed: one scenario
    sc = Scenario("validation", "validation roads", tuple(v.roads), speed=float(v.speeds[0]),
                  steps=c.max_steps, dt=c.dt, substeps=c.substeps)
    passive = baseline("paper", vehicle=c.vehicle, scenario_list=[sc])
    return evaluate(policy, "paper", vehicle=c.vehicle, passive=passive)["validation"].change


@pytest.mark.parametrize("name, select_on", [("fast", "claims"), ("fast-half", "comfort")])
def test_the_trainers_validation_is_what_evaluate_reports(name, select_on):
    trainer = Trainer(preset(name, episodes=1, envs=2, validation_roads=3, select_on=select_on),
                      progress=False)
    policy = trainer.policy()                       # the seeded initial actor: it acts
    assert np.abs(policy.act(np.ones((1, trainer.obs_dim)))).max() > 1e-3
    change = _evaluated(trainer, policy)
    assert VALIDATION_METRICS == SELECTED_ON and set(SELECTED_ON.values()) <= set(METRICS)
    ours = trainer.validation.metrics(policy)
    assert set(ours) == set(SELECTED_ON)
    for key, metric in SELECTED_ON.items():
        assert ours[key] == pytest.approx(change[metric], abs=TOL), key
    theirs = {key: change[metric] for key, metric in SELECTED_ON.items()}
    for rule in SELECTIONS:
        assert score(ours, rule) == pytest.approx(score(theirs, rule), abs=TOL), rule
    row: dict = {}
    trainer._validate(row)                          # the training loop's own call
    assert row["val_score"] == pytest.approx(score(theirs, select_on), abs=TOL)
    assert row["val_velocity"] == pytest.approx(change["mean_abs_v_b"], abs=TOL)
    assert row["val_acceleration"] == pytest.approx(change["sampled_mean_abs_a_b"], abs=TOL)
