"""Domain randomisation inside the car APG trainer's loss (`agents.apg.car_randomise`).

Off by default, the trainer is the one it was: its first two losses and weights are the
values main's code gave (pinned below, 1e-10 relative). A group's draw is a function of
(seed, iteration) alone and of no other range; with every range zero the grouped loss and
step are the nominal ones to 1e-12; randomised iterations run on both cars, their passive
reference on the same plant draw; bad ranges are refused with one line before any work.
"""

import dataclasses

import numpy as np
import pytest
import torch

from suspensionlab.agents.apg.car_randomise import draw_groups, group_rows
from suspensionlab.agents.apg.cars import CarAPGConfig, CarAPGTrainer, training_roads
from suspensionlab.common.validation import InputError

TINY = dict(roads=3, steps=60, substeps=2, hidden=(8,), iterations=2, hump_fraction=0.3)
RANDOM = dict(groups=2, actuator_lag=(0.002, 0.01), actuator_delay=(0, 2),
              sensor_noise=(0.0, 0.05), spread="payload+tyre+damper-wear")

MAIN = {
    "half": ([2.25115466865021, 1.5051909257165057], 15.868781517862415),
    "full-lqr": ([2.6627527129062263, 1.7953313693542956], 36.40677162709937),
}
"""Losses of iterations 1, 2 and Σ|weights| after them, from main's trainer (commit
27ce28c, before randomisation existed) on `TINY`: "half" the defaults, "full-lqr" the full
car cloned from its LQR (init_iterations 1, init_epochs 20)."""


def _abs_sum(trainer) -> float:
    return float(sum(p.detach().abs().sum() for p in trainer.actor.parameters()))


@pytest.mark.parametrize("case, kw", [
    ("half", {}), ("full-lqr", dict(vehicle="full", init_law="lqr", init_iterations=1,
                                    init_epochs=20))])
def test_off_by_default_the_trainer_is_mains(case, kw):
    t = CarAPGTrainer(CarAPGConfig(**TINY, **kw))
    assert not t.config.randomised
    rows = t.train(progress=False)
    losses, total = MAIN[case]
    np.testing.assert_allclose([r["loss"] for r in rows], losses, rtol=1e-10)
    assert _abs_sum(t) == pytest.approx(total, rel=1e-10)


def test_a_draw_is_a_function_of_seed_and_iteration_alone():
    params = CarAPGTrainer(CarAPGConfig(**TINY)).model.params
    c = CarAPGConfig(**{**TINY, "roads": 5}, **{**RANDOM, "groups": 3})
    a, b = draw_groups(c, 4, params), draw_groups(c, 4, params)
    key = lambda ds: [(d.rows, d.lag, d.delay, d.noise, d.params, d.sensor_seeds)  # noqa: E731
                      for d in ds]
    assert key(a) == key(b) and key(a) != key(draw_groups(c, 5, params))
    assert key(a) != key(draw_groups(dataclasses.replace(c, seed=1), 4, params))
    assert [d.rows for d in a] == group_rows(5, 3) == [slice(0, 2), slice(2, 4), slice(4, 5)]
    for d in a:
        assert 0.002 <= d.lag <= 0.01 and d.delay in (0, 1, 2) and 0 <= d.noise <= 0.05
        assert d.params != params
    # Switching a range off changes that quantity only: the others are drawn the same.
    off = draw_groups(dataclasses.replace(c, actuator_lag=(0.0, 0.0)), 4, params)
    assert [(d.delay, d.noise, d.params) for d in off] == [(d.delay, d.noise, d.params)
                                                            for d in a]
    assert all(d.lag == 0.0 for d in off)
    # The noise of a car comes from fresh generators: every run of the group reads the same.
    assert np.array_equal(a[0].rngs()[1].random(3), a[0].rngs()[1].random(3))
    delays = {d.delay for k in range(40) for d in draw_groups(c, k, params)}
    assert delays == {0, 1, 2}


def test_all_ranges_zero_is_the_nominal_path():
    """Three groups with nothing drawn: the same losses and weights as the one closed loop,
    to 1e-12 (only the batching differs)."""
    a = CarAPGTrainer(CarAPGConfig(**TINY))
    b = CarAPGTrainer(CarAPGConfig(**TINY, groups=3))
    assert b.config.randomised and not a.config.randomised
    ra, rb = a.train(progress=False), b.train(progress=False)
    np.testing.assert_allclose([r["loss"] for r in rb], [r["loss"] for r in ra], rtol=1e-12)
    for p, q in zip(a.actor.parameters(), b.actor.parameters(), strict=True):
        torch.testing.assert_close(p, q, rtol=0, atol=1e-12)


@pytest.mark.parametrize("vehicle", ["half", "full"])
def test_a_randomised_iteration_runs_on_each_car(vehicle):
    """Finite loss and gradient, a step that differs from the nominal one; the groups'
    passive reference is on their own plant draw (not the nominal car's)."""
    c = CarAPGConfig(vehicle=vehicle, **{**TINY, "iterations": 1}, **RANDOM)
    t, nominal = CarAPGTrainer(c), CarAPGTrainer(CarAPGConfig(vehicle=vehicle, **TINY))
    row, base = t.step(), nominal.step()
    assert np.isfinite(row["loss"]) and row["grad_norm"] > 0
    assert row["loss"] != base["loss"]
    draws = draw_groups(c, 1, t.model.params)
    groups = [(d, *d.twin(c, t.obs_rms)) for d in draws]
    assert all(tw.actuator_spec is not None or d.lag == d.delay == 0 for d, tw, _ in groups)
    roads, speeds = training_roads(c, 1)
    h = t.heights(roads, speeds)
    with torch.no_grad():
        passive = t.group_values(t._passive, groups, roads, speeds, h)
        plain, _ = t.objective_values(t._passive, roads, speeds, h)
    assert passive.shape == plain.shape and not torch.allclose(passive, plain)


@pytest.mark.parametrize("kw, field", [
    (dict(groups=4), "groups"), (dict(actuator_lag=(0.01, 0.0)), "actuator_lag"),
    (dict(actuator_lag=(0.0, float("nan"))), "actuator_lag"),
    (dict(actuator_delay=(-1, 2)), "actuator_delay"),
    (dict(actuator_delay=(0, 1.5)), "actuator_delay"),
    (dict(actuator_delay=(0, 60)), "actuator_delay"),
    (dict(sensor_noise=(0.0, 0.1, 0.2)), "sensor_noise"),
    (dict(sensor_noise=-0.1), "sensor_noise"), (dict(spread="nope"), "spread"),
    (dict(spread={"payload": 1.5}), "spread.payload"), (dict(weights={"seat": -1}), "weights"),
    (dict(weights={"comfort": 1}), "weights")])
def test_bad_ranges_are_refused_with_one_line(kw, field):
    with pytest.raises(InputError) as e:
        CarAPGConfig(**{**TINY, **kw})
    assert str(e.value).startswith(field) and "\n" not in str(e.value)


def test_one_number_is_a_fixed_range():
    c = CarAPGConfig(**TINY, actuator_lag=0.005, actuator_delay=2, sensor_noise=0.02)
    assert (c.actuator_lag, c.actuator_delay, c.sensor_noise) == ((0.005, 0.005), (2, 2),
                                                                  (0.02, 0.02))
    assert c.randomised and not CarAPGConfig(**TINY, spread="none").randomised
