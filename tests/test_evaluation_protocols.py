"""Protocols, `evaluate`, and the policies `evaluate` accepts (ours and the authors' .pt)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.controllers.base import Passive
from suspensionlab.controllers.policy import authors_actor_path, load_policy
from suspensionlab.evaluation import runner as evaluate_module
from suspensionlab.evaluation.metrics import METRICS
from suspensionlab.evaluation.protocols import run_scenario, scenarios
from suspensionlab.evaluation.runner import baseline, evaluate, evaluate_many
from suspensionlab.roads.paper import MULTIHUMP_STARTS, paper_hump_road, paper_iso_road
from suspensionlab.roads.seeds import evaluation_seeds

try:
    import torch
except ImportError:  # torch is a dependency; only the authors' .pt tests need it
    torch = None
needs_torch = pytest.mark.skipif(torch is None, reason="torch is not installed")

REPO = Path(__file__).resolve().parents[1]
REFERENCE_ACTOR = authors_actor_path()


def short(protocol="paper", k=2, steps=150):
    """The protocol's scenarios cut to `steps` control steps (fast tests)."""
    return [dataclasses.replace(s, steps=steps) for s in scenarios(protocol, k)]


def test_paper_scenarios():
    scs = scenarios("paper", 3)
    assert [s.name for s in scs] == ["hump", "multihump", "iso_E"]
    for s in scs:
        assert (s.k, s.steps, s.dt, s.speed, s.substeps) == (3, 1000, 0.01, 1.0, 1)
    hump, multi, iso = scs
    np.testing.assert_array_equal(hump.roads[2].height, paper_hump_road().height)
    np.testing.assert_array_equal(multi.roads[0].height,
                                  paper_hump_road(MULTIHUMP_STARTS).height)
    assert hump.seeds is None and [h[0] for h in multi.humps] == list(MULTIHUMP_STARTS)
    assert iso.seeds == tuple(evaluation_seeds(3))
    np.testing.assert_array_equal(
        iso.roads[1].height, paper_iso_road("E", np.random.default_rng(iso.seeds[1])).height)
    assert not np.array_equal(iso.roads[0].height, iso.roads[1].height)
    assert len(scenarios("paper")[2].roads) == 50


def test_standard_scenarios():
    scs = scenarios("standard", 1)
    names = [s.name for s in scs]
    assert len(scs) == 17 and names[:3] == ["iso_A@10", "iso_A@20", "iso_A@30"]
    assert names[-2:] == ["hump@5", "multihump@5"]
    by = {s.name: s for s in scs}
    assert [by[f"iso_C@{v}"].steps for v in (10, 20, 30)] == [2000, 1000, 666]
    assert all(s.substeps == 10 for s in scs)
    # Same spatial road at every speed of a class, different roads across classes.
    assert by["iso_C@10"].roads[0] is by["iso_C@30"].roads[0]
    assert by["iso_C@10"].seeds != by["iso_D@10"].seeds
    assert by["iso_C@10"].roads[0].length == pytest.approx(200.0)
    # The hump at 5 m/s is the paper's hump scaled in space: the same x_r(t).
    np.testing.assert_allclose(by["hump@5"].roads[0].sample(5.0, 0.01, 1001),
                               paper_hump_road().sample(1.0, 0.01, 1001), atol=1e-15)


@pytest.mark.parametrize("protocol, k", [("nope", None), ("paper", 0), ("paper", 1001),
                                         ("standard", 2.5)])
def test_bad_protocol_or_k(protocol, k):
    with pytest.raises(InputError, match="protocol|k"):
        scenarios(protocol, k)


def test_passive_against_passive_is_exactly_zero_everywhere():
    result = evaluate(Passive(), "paper", k=2)
    assert result.names == ["hump", "multihump", "iso_E"]
    for r in result.results:
        assert set(r.change) == set(METRICS)
        assert all(v == 0.0 for v in r.change.values()), r.change
        np.testing.assert_array_equal(r.settling, r.passive_settling)
        assert r.record.v_b.shape == (2, 1000)
    hump = result["hump"]
    # The hump roads are deterministic: the K runs are identical.
    np.testing.assert_array_equal(hump.record.v_b[0], hump.record.v_b[1])
    assert hump.metrics["mean_actuator_power"] == 0.0
    assert 0 < hump.settling[0, 0] < 5.0


def test_passive_baseline_is_simulated_once(monkeypatch):
    scs = short(k=1, steps=50)
    monkeypatch.setattr(evaluate_module, "scenarios", lambda protocol, k, roads="test": scs)
    calls = []
    real = evaluate_module.run_scenarios

    def counting(jobs, vehicle=None, done=None):
        calls.extend(controller.name for controller, _, _ in jobs)
        return real(jobs, vehicle, done)

    monkeypatch.setattr(evaluate_module, "run_scenarios", counting)

    class Half(Passive):
        name = "half"

        def act(self, obs):
            return np.full((obs.shape[0], 2), 0.5)

    results = evaluate_many([Half(), Passive()], "paper", k=1)
    assert calls.count("passive") == 3 + 3 and calls.count("half") == 3
    assert results[0].results[0].passive_record is results[1].results[0].passive_record
    assert [r.controller for r in results] == ["half", "passive"]
    base = baseline("paper", 1)
    with pytest.raises(InputError, match="baseline"):
        evaluate(Half(), "standard", passive=base)


def test_a_controller_per_scenario_from_a_callable():
    scs = short(k=2, steps=120)
    base = baseline("paper", 2, scenario_list=scs)
    seen = []

    def build(scenario):
        seen.append(scenario.name)
        return Passive()

    result = evaluate(build, "paper", passive=base)
    assert seen == ["hump", "multihump", "iso_E"] and result.controller == "passive"
    assert all(v == 0.0 for r in result.results for v in r.change.values())


def _authors_state(gen, out_bias=None, zero_output=False):
    shapes = {"hidden1.weight": (16, 6), "hidden1.bias": (16,), "hidden2.weight": (16, 16),
              "hidden2.bias": (16,), "output.weight": (2, 16), "output.bias": (2,)}
    state = {k: torch.randn(s, generator=gen) for k, s in shapes.items()}
    if zero_output:
        state["output.weight"] = torch.zeros(2, 16)
    if out_bias is not None:
        state["output.bias"] = torch.tensor(out_bias)
    return state


def _torch_actor(state, obs):
    x = torch.as_tensor(obs, dtype=torch.float32)
    x = torch.relu(x @ state["hidden1.weight"].T + state["hidden1.bias"])
    x = torch.relu(x @ state["hidden2.weight"].T + state["hidden2.bias"])
    return torch.tanh(x @ state["output.weight"].T + state["output.bias"]).numpy()


@needs_torch
def test_authors_layout_pt_loads_and_matches_a_torch_forward(tmp_path):
    gen = torch.Generator().manual_seed(0)
    state = _authors_state(gen)
    path = tmp_path / "actor.pt"
    torch.save(state, path)
    policy = load_policy(path)
    obs = np.random.default_rng(1).normal(scale=0.5, size=(64, 6))
    np.testing.assert_allclose(policy.act(obs), _torch_actor(state, obs), atol=1e-5)


@needs_torch
@pytest.mark.parametrize("bias, expect", [
    # output 0 → damping c_a = 600·a0; output 1 → stiffness k_a = 5000·a1 (a1 > 0), 2500·a1 else
    ((0.5, -0.3), (600 * math.tanh(0.5), 2500 * math.tanh(-0.3))),
    ((-0.4, 0.7), (600 * math.tanh(-0.4), 5000 * math.tanh(0.7))),
])
def test_authors_outputs_map_to_damping_then_stiffness(tmp_path, bias, expect):
    gen = torch.Generator().manual_seed(3)
    path = tmp_path / "actor.pt"
    torch.save(_authors_state(gen, out_bias=bias, zero_output=True), path)
    rec = run_scenario(load_policy(path), short(k=1, steps=30)[0])
    np.testing.assert_allclose(rec.c_a, expect[0], rtol=1e-6)
    np.testing.assert_allclose(rec.k_a, expect[1], rtol=1e-6)


@needs_torch
def test_wrong_keys_or_shapes_give_a_clear_error(tmp_path):
    gen = torch.Generator().manual_seed(0)
    bad_keys = {("fc1" + k[7:] if k.startswith("hidden1") else k): v
                for k, v in _authors_state(gen).items()}
    torch.save(bad_keys, tmp_path / "keys.pt")
    with pytest.raises(InputError, match="missing keys .*hidden1.weight"):
        load_policy(tmp_path / "keys.pt")
    bad_shape = _authors_state(gen)
    bad_shape["hidden1.weight"] = torch.zeros(16, 5)
    torch.save(bad_shape, tmp_path / "shape.pt")
    with pytest.raises(InputError, match="layer 0"):
        load_policy(tmp_path / "shape.pt")
    torch.save(torch.zeros(3), tmp_path / "tensor.pt")
    with pytest.raises(InputError, match="not a state_dict"):
        load_policy(tmp_path / "tensor.pt")


@needs_torch
@pytest.mark.skipif(not REFERENCE_ACTOR.is_file(), reason=f"no {REFERENCE_ACTOR}")
def test_reference_authors_actor_on_the_single_hump():
    # Regression values of this implementation (measured once, K = 1 suffices: the hump is
    # deterministic), tolerance 0.05 percentage points; the seed's Table II has −44.40 and
    # −43.67 for these two.
    policy = load_policy(REFERENCE_ACTOR)
    sc = scenarios("paper", 1)[0]
    rec, ref = run_scenario(policy, sc), run_scenario(Passive(), sc)
    from suspensionlab.evaluation.metrics import paper_metrics

    pm = paper_metrics(rec, ref)
    assert pm["mean_abs_v_b"] == pytest.approx(-37.77, abs=0.05)
    assert pm["sampled_mean_abs_a_b"] == pytest.approx(-37.17, abs=0.05)   # seed-sampled
    assert pm["mean_abs_a_b"] == pytest.approx(-36.81, abs=0.05)           # true time


def test_standard_protocol_end_to_end_with_k_1(tmp_path):
    """Every scenario of the standard protocol runs, with the metrics and JSON it promises."""
    from suspensionlab.controllers import make_controller
    from suspensionlab.evaluation import to_json, write_json

    result = evaluate(make_controller("skyhook"), "standard", k=1)
    names = result.names
    assert len(names) == 5 * 3 + 2 and "iso_A@10" in names and "multihump@5" in names
    for r in result.results:
        assert r.record.v_b.shape == (1, r.scenario.steps)
        assert np.isfinite(list(r.metrics.values())).all()
    # Skyhook lowers the body velocity against passive on the roughest class at every speed.
    for v in (10, 20, 30):
        assert result[f"iso_E@{v}"].change["mean_abs_v_b"] < 0
    path = write_json(to_json(result, policy="skyhook"), tmp_path / "standard.json")
    assert path.stat().st_size > 1000
