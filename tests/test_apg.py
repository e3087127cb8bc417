"""The APG trainer: its adjoint's forward pass against the differentiable closed loop
(`rollout.differentiable`, itself pinned to `Rollout`), its gradient against autograd through
that loop and against finite differences, the config's checks, resume, the CLI."""

import hashlib
import json

import numpy as np
import pytest
import torch

from suspensionlab.agents.apg.adjoint import run
from suspensionlab.agents.apg.closed_loop import CarMatrices
from suspensionlab.agents.apg.config import APGConfig, preset
from suspensionlab.agents.apg.policy_net import PreviewActor
from suspensionlab.agents.apg.trainer import (
    BEST_FILE,
    CONFIG_FILE,
    APGTrainer,
    heights_of,
    training_roads,
)
from suspensionlab.cli import main
from suspensionlab.common.validation import InputError
from suspensionlab.controllers.policy import load_policy_file
from suspensionlab.roads.paper import paper_iso_road
from suspensionlab.rollout.differentiable import DifferentiableRollout
from suspensionlab.rollout.engine import sample_roads
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle.model import QuarterCar
from suspensionlab.vehicle.params import PAPER

CAR = CarMatrices.of(PAPER, 0.01)
OBS = "state-preview:20"


def _actor(seed=1, gain=3.0, obs=OBS):
    """An actor far from passive (large output weights): the actions switch and saturate."""
    return PreviewActor(obs, (16, 16), APGConfig().scales, torch.Generator().manual_seed(seed),
                        init_gain=gain)


def _twin(actor, roads, steps, obs=OBS):
    """The differentiable closed loop (`Rollout`'s, in torch) of `actor` on paper roads at
    the paper's 1 m/s: its trajectory and the adjoint's heights of the same roads."""
    twin = DifferentiableRollout(QuarterCar(PAPER), 0.01, steps, 1, obs)
    n_ahead = int(obs.split(":")[1]) if ":" in obs else 0
    H = sample_roads(roads, [1.0] * len(roads), twin.model, 0.01, twin.n_road)
    return twin.run(actor, H), heights_of(roads, steps, n_ahead)


@pytest.mark.parametrize("obs", [OBS, "state"])
def test_adjoint_forward_pass_is_the_closed_loop(obs):
    """Same actor, same roads: the adjoint's ẋ_b, true-time and seed-sampled ẍ_b equal the
    differentiable closed loop's (pinned to `Rollout` in test_rollout_differentiable) sample
    by sample, and the policy file drives `simulate` to the same mean |ẍ_b|."""
    actor = _actor(obs=obs)
    roads = [paper_iso_road("E", np.random.default_rng(s)) for s in (5, 6)]
    steps = 300
    with torch.no_grad():
        tr, H = _twin(actor, roads, steps, obs)
    layers = [(m.weight.detach().numpy(), m.bias.detach().numpy()) for m in actor.linears()]
    res = run(layers, actor.T.numpy(), H.numpy(), obs, CAR, steps, grad=False)
    assert np.abs(tr.setting[..., 0].numpy()).max() > 500                    # it acts
    assert np.abs(tr.setting[..., 1].numpy()).max() > 2000
    # RK4 as one matrix per step in both: rounding only.
    np.testing.assert_allclose(res.v_b, tr.v_b.numpy(), rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.a_b, tr.a_b_dense.numpy(), rtol=0, atol=1e-7)
    np.testing.assert_allclose(res.a_b_sampled, tr.a_b.numpy(), rtol=0, atol=1e-7)
    rec = simulate(None, roads, actor.to_policy(), steps=steps)   # float32 observations
    mean = lambda a: float(np.abs(a).mean())  # noqa: E731
    assert mean(res.a_b) == pytest.approx(mean(rec.a_b_dense), rel=2e-3)


def test_adjoint_equals_autograd():
    """The hand-written adjoint's gradient is autograd's through the differentiable closed
    loop (`rollout.differentiable`)."""
    actor = _actor(seed=2)
    roads = training_roads(APGConfig(roads=2, seed=3), 0)
    steps = 120
    tr, H = _twin(actor, roads, steps)
    loss = (0.7 * tr.v_b.abs().sum() + 0.2 * tr.a_b_dense.abs().sum()
            + 0.1 * tr.a_b.abs().sum())
    loss.backward()
    layers = [(m.weight.detach().numpy(), m.bias.detach().numpy()) for m in actor.linears()]
    res = run(layers, actor.T.numpy(), H.numpy(), OBS, CAR, steps, 0.7, 0.2, 0.1)
    # Two arithmetics of one loop (the twin: `Rollout`'s pieces): rounding only.
    assert res.loss == pytest.approx(float(loss.detach()), rel=1e-10)
    for (gw, gb), m in zip(res.grads, actor.linears(), strict=True):
        assert np.abs(m.weight.grad.numpy()).max() > 0
        # A saturating actor over 120 steps: the two arithmetics' rounding grows to ~2e-7
        # relative in a few components (~1e-9 of the largest); a wrong term is O(1).
        np.testing.assert_allclose(gw, m.weight.grad.numpy(), rtol=1e-6,
                                   atol=1e-8 * np.abs(m.weight.grad.numpy()).max())
        np.testing.assert_allclose(gb, m.bias.grad.numpy(), rtol=1e-6,
                                   atol=1e-8 * np.abs(m.bias.grad.numpy()).max())


def test_adjoint_gradient_is_the_derivative():
    """A central difference of the loss along one weight agrees with the adjoint."""
    actor = _actor(seed=4, gain=0.5)
    H = heights_of(training_roads(APGConfig(roads=2), 1), 80, 20).numpy()
    layers = [(m.weight.detach().numpy().copy(), m.bias.detach().numpy().copy())
              for m in actor.linears()]
    T = actor.T.numpy()
    g = run(layers, T, H, OBS, CAR, 80, 1.0, 0.1).grads[0][0][3, 7]
    eps = 1e-6
    vals = []
    for sgn in (1, -1):
        lay = [(w.copy(), b.copy()) for w, b in layers]
        lay[0][0][3, 7] += sgn * eps
        vals.append(run(lay, T, H, OBS, CAR, 80, 1.0, 0.1, grad=False).loss)
    assert g == pytest.approx((vals[0] - vals[1]) / (2 * eps), rel=1e-4)


@pytest.mark.parametrize("bad", [{"roads": 0}, {"iterations": -1}, {"lr": 0.0},
                                 {"lr_final": 1.0}, {"observation": "preview:10"},
                                 {"observation": "nope"}, {"hidden": []}, {"scales": [1, 2]},
                                 {"w_v": 0.0, "w_a": 0.0}, {"select_on": "best"},
                                 {"road_class": "Z"}, {"seed": -1}, {"minutes": 0},
                                 {"roads": 10**9}, {"validation_steps": 0},
                                 {"validation_steps": 2.5}])
def test_config_rejects_bad_values(bad):
    with pytest.raises(InputError):
        preset("apg-preview", **bad)
    with pytest.raises(InputError):
        preset("apg", **bad)


def test_causal_preset_trains_and_validates_on_the_protocols_episodes():
    """``apg``: the causal actor (state, x_r, ẋ_r), short training episodes, validation
    over `validation_steps`; a tiny run of it learns (its loss falls)."""
    c = preset("apg")
    assert (c.observation, c.validation_steps, c.select_on) == ("state", 1000, "objective")
    trainer = APGTrainer(preset("apg", steps=60, roads=4, iterations=6, validation_roads=2,
                                validation_steps=120, validate_every=3), progress=False)
    assert trainer.validation.shape == (4, 121)            # 2 roads, the hump, the multi-hump
    res = trainer.train()
    assert [r["iteration"] for r in res.rows if "score" in r] == [0, 3, 6]
    assert res.rows[-1]["loss"] < res.rows[1]["loss"]
    assert res.policy.observation == "state"


TINY = dict(steps=40, roads=2, iterations=4, validation_roads=2, validate_every=2,
            checkpoint_every=2, observation=OBS, hidden=(8,))


def test_resume_continues_as_the_uninterrupted_run(tmp_path):
    straight = APGTrainer(preset("apg-preview", **TINY), tmp_path / "a", progress=False)
    full = straight.train()
    half = APGTrainer(preset("apg-preview", **TINY), tmp_path / "b", progress=False)
    assert half.train(until=3).stopped_by == "until"          # between two checkpoints
    resumed = APGTrainer.resume(tmp_path / "b", progress=False)
    assert resumed.iteration == 3
    again = resumed.train()
    for a, b in zip(straight.actor.parameters(), resumed.actor.parameters(), strict=True):
        assert torch.equal(a, b)
    assert again.best_iteration == full.best_iteration
    np.testing.assert_array_equal(again.policy.weights[0], full.policy.weights[0])
    saved = load_policy_file(tmp_path / "a" / BEST_FILE)
    np.testing.assert_allclose(saved.weights[0], full.policy.weights[0], rtol=1e-6, atol=1e-7)
    assert saved.observation == OBS


def test_cli_trains_exports_and_rejects_bad_input(tmp_path, capsys):
    run_dir, out = tmp_path / "run", tmp_path / "ship"
    sets = [f"--set={k}={json.dumps(v) if not isinstance(v, str) else v}"
            for k, v in {**TINY, "hidden": [8], "iterations": 2}.items()]
    assert main(["train", "--preset", "apg-preview", "--out", str(run_dir), *sets,
                 "--no-progress", "--export", str(out)]) == 0
    printed = capsys.readouterr().out
    for path in (run_dir / CONFIG_FILE, run_dir / "best_policy.safetensors",
                 out / "pretrained-preview.json"):
        assert f"wrote {path}\n" in printed, printed                     # listed at the end
    info = json.loads((out / "pretrained-preview.json").read_text())
    assert info["preview_samples"] == 20 and info["preview_horizon_s"] == pytest.approx(0.2)
    assert info["command"].startswith("suspensionlab train --preset apg-preview")
    assert set(info["evaluation"]["scenarios"]) == {"hump", "multihump", "iso_E"}
    shipped = (out / "pretrained-preview.safetensors").read_bytes()
    assert info["policy_sha256"] == hashlib.sha256(shipped).hexdigest()   # one pair
    assert (run_dir / CONFIG_FILE).is_file()
    for argv in (["--preset", "apg-preview", "--out", str(tmp_path / "x"), "--set", "roads=0"],
                 ["--preset", "apg-preview", "--out", str(tmp_path / "y"), "--episodes", "3"],
                 ["--preset", "apg-preview", "--out", str(tmp_path / "z"), "--set", "gamma=1"],
                 ["--preset", "apg-preview", "--out", str(run_dir)]):
        assert main(["train", *argv, "--no-progress"]) == 2, argv
    assert not (tmp_path / "x").exists()


def test_humps_and_warm_start(tmp_path):
    """hump_weight adds the paper's humps to each iteration's loss (and their cells to the
    score); init_from starts from another run's best actor, and refuses a different one."""
    tiny = {**TINY, "steps": 160}              # the hump is crossed from t = 1 to 1.5 s
    first = APGTrainer(preset("apg-preview", **{**tiny, "iterations": 2}), tmp_path / "a",
                       progress=False)
    res = first.train()
    assert {"hump_q3_abs_v_b", "multihump_q3_abs_a_b"} <= set(res.best_change)
    warm = APGTrainer(preset("apg-preview", **{**tiny, "iterations": 2, "hump_weight": 0.5,
                                               "init_from": str(tmp_path / "a")}),
                      tmp_path / "b", progress=False)
    np.testing.assert_array_equal(warm.policy().weights[0], res.policy.weights[0])
    out = warm.train()
    assert out.best_score == min(
        [out.best_change[k] / v for k, v in
         {"mean_abs_v_b": -43.58, "q3_abs_v_b": -45.06, "mean_abs_a_b": -17.22,
          "q3_abs_a_b": -18.62, "sampled_mean_abs_a_b": -17.22,
          "sampled_q3_abs_a_b": -18.62, "hump_q3_abs_v_b": -60.76,
          "hump_q3_abs_a_b": -69.82, "hump_sampled_q3_abs_a_b": -69.82,
          "multihump_q3_abs_a_b": -45.08, "multihump_sampled_q3_abs_a_b": -45.08}.items()])
    with pytest.raises(InputError, match="widths"):
        APGTrainer(preset("apg-preview", **{**tiny, "hidden": (4,),
                                            "init_from": str(tmp_path / "a")}))
    with pytest.raises(InputError):
        APGTrainer(preset("apg-preview", **{**TINY, "init_from": str(tmp_path / "none")}))


def test_cli_until_stops_a_run_that_resume_finishes_as_the_straight_run(tmp_path):
    """--until N stops after iteration N, checkpointed (the schedule still spans
    `iterations`): the shipped policy's stages were stopped so (BENCHMARKS.md)."""
    sets = [f"--set={k}={json.dumps(v) if not isinstance(v, str) else v}"
            for k, v in {**TINY, "hidden": [8]}.items()]
    straight, cut = tmp_path / "straight", tmp_path / "cut"
    assert main(["train", "--preset", "apg-preview", "--out", str(straight), *sets,
                 "--no-progress"]) == 0
    assert main(["train", "--preset", "apg-preview", "--out", str(cut), *sets, "--until", "3",
                 "--no-progress"]) == 0
    assert APGTrainer.resume(cut, progress=False).iteration == 3
    assert main(["train", "--resume", str(cut), "--until", "2", "--no-progress"]) == 2
    assert main(["train", "--resume", str(cut), "--no-progress"]) == 0
    a, b = load_policy_file(straight / BEST_FILE), load_policy_file(cut / BEST_FILE)
    for wa, wb in zip(a.weights, b.weights, strict=True):
        np.testing.assert_array_equal(wa, wb)
    assert main(["train", "--preset", "fast", "--out", str(tmp_path / "d"), "--until", "3",
                 "--no-progress"]) == 2
    assert main(["train", "--preset", "apg-preview", "--out", str(tmp_path / "e"), *sets,
                 "--until", "0", "--no-progress"]) == 2


def test_cli_trains_the_causal_preset(tmp_path):
    """``suspensionlab train --preset apg`` runs the APG trainer with the causal preset."""
    sets = [f"--set={k}={v}" for k, v in {"steps": 40, "roads": 2, "iterations": 2,
                                           "validation_roads": 2, "validation_steps": 60,
                                           "hidden": "[8]"}.items()]
    assert main(["train", "--preset", "apg", "--out", str(tmp_path / "run"), *sets,
                 "--no-progress"]) == 0
    saved = json.loads((tmp_path / "run" / CONFIG_FILE).read_text())
    assert saved["preset"] == "apg" and saved["observation"] == "state"
    assert load_policy_file(tmp_path / "run" / BEST_FILE).observation == "state"
