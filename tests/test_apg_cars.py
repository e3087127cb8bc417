"""The car APG trainer (`agents.apg.cars`) and its comfort objective (`agents.apg.comfort`).

The objective's values are the standard protocol's metrics (`evaluation.metrics` of a
`simulate` record driven by the same actor on the same road) to 1e-9 relative; its
weighting is `evaluation.comfort.weighted_acceleration`'s to 1e-12; the trainer is
deterministic in its seed, its roads are the protocol's mix, and a gradient step lowers
the loss.
"""

import numpy as np
import pytest
import torch

from suspensionlab.agents.apg import comfort
from suspensionlab.agents.apg.cars import CarAPGConfig, CarAPGTrainer, training_roads
from suspensionlab.common.validation import InputError
from suspensionlab.evaluation.comfort import weighted_acceleration
from suspensionlab.evaluation.metrics import metrics
from suspensionlab.roads.standard import STANDARD_HUMP_SPEED as HUMP_SPEED
from suspensionlab.roads.standard import STANDARD_SPEEDS as SPEEDS
from suspensionlab.rollout.differentiable import TorchController
from suspensionlab.rollout.simulate import simulate

TINY = dict(roads=3, steps=60, substeps=2, hidden=(8,), iterations=2, hump_fraction=0.3)


@pytest.mark.parametrize("rotational", [False, True])
def test_weighting_is_the_evaluations(rotational):
    """comfort.weighted (torch) equals weighted_acceleration (numpy) to 1e-12 m/s²."""
    a = np.random.default_rng(0).standard_normal((3, 700))
    got = comfort.weighted(torch.tensor(a), 200.0, rotational).numpy()
    want = weighted_acceleration(a, 1 / 200.0, rotational=rotational)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert np.abs(want).max() > 0.1


@pytest.mark.parametrize("vehicle", ["half", "full"])
def test_objective_values_are_the_protocols_metrics(vehicle):
    """Per road: seat Wk a_w, We pitch/roll, RMS deflection and RMS tyre load ratio of the
    twin equal `metrics` of `simulate` with the same actor, to 1e-9 relative."""
    t = CarAPGTrainer(CarAPGConfig(vehicle=vehicle, **TINY))
    with torch.no_grad():
        for p in t.actor.parameters():
            p.mul_(5.0)                                    # an actor that acts
    roads, speeds = training_roads(t.config, 0)
    with torch.no_grad():
        got, _ = t.objective_values(t.actor, roads, speeds)
    ctl = TorchController(t.actor, t.config.observation)
    for i, (road, v) in enumerate(zip(roads, speeds, strict=True)):
        rec = simulate(t.model, [road], ctl, 0.01, t.config.steps, v, t.config.substeps)
        m = metrics(rec, t.model)
        want = [m["wk_rms_a_seat"], m["we_rms_a_pitch"], m["we_rms_a_roll"],
                m["rms_deflection"], m["rms_tyre_load_ratio"]]
        np.testing.assert_allclose(got[i].numpy(), want, rtol=1e-9, atol=1e-14)
        assert want[0] > 0 and want[3] > 0


def test_the_trainer_is_deterministic_and_descends():
    """The same config gives the same weights after two iterations; a small gradient step
    lowers the loss on the same roads."""
    a, b = (CarAPGTrainer(CarAPGConfig(**TINY)) for _ in range(2))
    a.train(progress=False)
    b.train(progress=False)
    for p, q in zip(a.actor.parameters(), b.actor.parameters(), strict=True):
        assert torch.equal(p, q)
    roads, speeds = training_roads(a.config, 5)
    with torch.no_grad():
        passive, _ = a.objective_values(a._passive, roads, speeds)
    loss = comfort.loss(a.objective_values(a.actor, roads, speeds)[0], passive,
                        a.config.weights)
    grads = torch.autograd.grad(loss, list(a.actor.parameters()))
    norm = torch.sqrt(sum((g ** 2).sum() for g in grads))
    with torch.no_grad():
        for p, g in zip(a.actor.parameters(), grads, strict=True):
            p.sub_(1e-3 * g / norm)
        after = comfort.loss(a.objective_values(a.actor, roads, speeds)[0], passive,
                             a.config.weights)
    assert float(after) < float(loss)


def test_training_roads_are_the_protocols_mix():
    """A function of (seed, iteration); ISO roads at 10, 20, 30 m/s with two tracks and the
    5 m/s humps at about `hump_fraction`; another seed, other roads."""
    c = CarAPGConfig(roads=200, hump_fraction=0.2)
    roads, speeds = training_roads(c, 3)
    again, _ = training_roads(c, 3)
    other, _ = training_roads(CarAPGConfig(roads=200, hump_fraction=0.2, seed=1), 3)

    def heights(road) -> np.ndarray:
        return road.left.height if hasattr(road, "left") else road.height

    assert all(np.array_equal(heights(r), heights(s)) for r, s in zip(roads, again,
                                                                      strict=True))
    humps = sum(v == HUMP_SPEED for v in speeds)
    assert 20 <= humps <= 60 and set(speeds) == {*SPEEDS, HUMP_SPEED}
    iso = [r for r, v in zip(roads, speeds, strict=True) if v != HUMP_SPEED]
    assert all(hasattr(r, "left") and hasattr(r, "right") for r in iso)
    iso_other = [r for r in other if hasattr(r, "left")]
    assert not np.array_equal(heights(iso[0]), heights(iso_other[0]))


def test_bad_configs_are_refused():
    for kw in (dict(vehicle="quarter"), dict(roads=0), dict(hump_fraction=2.0),
               dict(init_law="passive"), dict(init_law="nope"), dict(init_epochs=0)):
        with pytest.raises(InputError):
            CarAPGConfig(**kw)


def test_a_law_that_reads_another_observation_is_refused_before_any_work():
    with pytest.raises(InputError, match="init_law") as e:
        CarAPGTrainer(CarAPGConfig(init_law="skyhook", **TINY))      # skyhook reads paper
    assert "\n" not in str(e.value)


def test_imitation_starts_the_actor_at_the_law():
    """After the cloning fit the actor acts as LQR does on LQR's own closed loop (mean
    squared action error below a quarter of passive's), deterministically; the first row
    reports the fit."""
    from suspensionlab.controllers.car_lqr import CarLQR

    c = CarAPGConfig(init_law="lqr", init_iterations=2, init_epochs=400,
                     **{**TINY, "hidden": (32,)})
    a, b = CarAPGTrainer(c), CarAPGTrainer(c)
    row = a.step()
    b.step()
    for p, q in zip(a.actor.parameters(), b.actor.parameters(), strict=True):
        assert torch.equal(p, q)
    assert 0 <= row["imitation_mse"] < 0.25
    fresh = CarAPGTrainer(c)
    roads, speeds = training_roads(c, 0)
    with torch.no_grad():
        fresh.actor.scale.copy_(a.actor.scale)
    fresh.imitate()
    law = CarLQR(fresh.model)
    seen = []

    def drive(obs):
        seen.append(obs)
        return torch.as_tensor(law.act(obs.numpy()))

    with torch.no_grad():
        fresh.twin.run(drive, fresh.heights(roads, speeds), roads, speeds)
        X = torch.cat(seen)
        want = torch.as_tensor(law.act(X.numpy()))
        err = ((fresh.actor(X) - want) ** 2).mean()
    assert float(err) < 0.25 * float((want ** 2).mean())
