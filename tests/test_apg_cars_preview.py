"""Preview actors on the cars (`agents.apg.cars` with ``state-preview:N``).

A short full-car run lowers the loss on roads it never trained on; cloning the car's LQR
(which reads ``state``) gives the law the state columns of the preview observation; the
exported `MLPPolicy` reads the preview observation, `simulate` with it gives the twin's
objective values (1e-7 relative: numpy's matrix products round otherwise than torch's)
and `evaluate` runs it; a preview sensor with noise trains deterministically and differs
from the ideal one.
"""

import json

import numpy as np
import pytest
import torch

from suspensionlab.agents.apg import comfort
from suspensionlab.agents.apg.cars import CarAPGConfig, CarAPGTrainer, training_roads
from suspensionlab.common.validation import InputError
from suspensionlab.evaluation.metrics import metrics
from suspensionlab.rollout.simulate import simulate

TINY = dict(vehicle="full", observation="state-preview:5", roads=4, steps=60, substeps=1,
            hidden=(16,), hump_fraction=0.25)


def _loss(t, roads, speeds) -> float:
    with torch.no_grad():
        passive, _ = t.objective_values(t._passive, roads, speeds, iteration=0)
        got, _ = t.objective_values(t.actor, roads, speeds, iteration=0)
    return float(comfort.loss(got, passive, t.config.weights))


def test_a_short_full_car_preview_run_lowers_its_loss():
    """On the roads of an iteration it never trains on: after 6 iterations at least 2 %
    below the loss after the first (measured: 2.722 → 2.592)."""
    t = CarAPGTrainer(CarAPGConfig(**TINY, iterations=6, lr=3e-2))
    roads, speeds = training_roads(t.config, 50)
    t.step()
    before = _loss(t, roads, speeds)
    t.train(progress=False)
    assert _loss(t, roads, speeds) < 0.98 * before


def test_the_lqr_clone_reads_the_state_columns_and_the_policy_the_preview():
    c = CarAPGConfig(**{**TINY, "hidden": (32,)}, iterations=1, init_law="lqr",
                     init_iterations=1, init_epochs=300)
    t = CarAPGTrainer(c)
    assert t.law_columns == slice(0, 22)           # the full car's S + 2C state columns
    row = t.step()
    assert 0 <= row["imitation_mse"] < 0.25
    policy = t.policy()
    assert policy.observation == "state-preview:5" and policy.weights[0].shape == (32, 42)
    roads, speeds = training_roads(c, 1)
    with torch.no_grad():
        got, _ = t.objective_values(t.actor, roads[:2], speeds[:2])
    for i in range(2):
        rec = simulate(t.model, [roads[i]], policy, 0.01, c.steps, speeds[i], c.substeps)
        m = metrics(rec, t.model)
        want = [m["wk_rms_a_seat"], m["we_rms_a_pitch"], m["we_rms_a_roll"],
                m["rms_deflection"], m["rms_tyre_load_ratio"]]
        np.testing.assert_allclose(got[i].numpy(), want, rtol=1e-7, atol=1e-12)


def test_the_exported_preview_policy_runs_in_evaluate():
    from suspensionlab.evaluation.protocols import standard_scenarios
    from suspensionlab.evaluation.runner import baseline, evaluate

    t = CarAPGTrainer(CarAPGConfig(**TINY, iterations=1))
    t.train(progress=False)
    sc = [s for s in standard_scenarios(1) if s.name.startswith("iso_D")][:1]
    r = evaluate(t.policy(), "standard", vehicle=t.model,
                 passive=baseline("standard", vehicle=t.model, scenario_list=sc))
    assert len(r.results) == 1 and np.isfinite(r.results[0].change["wk_rms_a_seat"])


def test_a_law_of_another_observation_is_refused_in_one_line():
    with pytest.raises(InputError, match="init_law = 'skyhook'") as e:
        CarAPGTrainer(CarAPGConfig(**TINY, init_law="skyhook"))
    assert "\n" not in str(e.value)


def test_a_noisy_preview_sensor_trains_deterministically():
    noisy = dict(noise=0.002, range=3.0)
    c = CarAPGConfig(**TINY, iterations=1, preview=noisy)
    assert CarAPGConfig.from_dict(json.loads(c.to_json())) == c
    a, b = CarAPGTrainer(c), CarAPGTrainer(c)
    ideal = CarAPGTrainer(CarAPGConfig(**TINY, iterations=1))
    ra, rb, ri = a.step(), b.step(), ideal.step()
    assert ra["loss"] == rb["loss"] and ra["loss"] != ri["loss"]
    with pytest.raises(InputError, match="preview"):
        CarAPGConfig(**{**TINY, "observation": "state"}, preview=noisy)
    assert CarAPGConfig(**TINY, preview={}).preview is None      # the ideal one
