"""The APG trainer's facts taken from their one source: the linear plant
(`vehicle.linear.linear_plant`), the seed's metrics (`evaluation.metrics`, through
`common.numbers.seed_statistics`) and the observation layout (`rollout.observations`).

Each test fails if the trainer kept a copy of its own: its matrices against the plant's
(exactly) and the derivative read by hand (1e-12), its validation values and selection
score against `evaluate` on the same policy and roads, its observation columns against a
permuted layout."""

import numpy as np
import pytest
import torch

from suspensionlab.agents.apg import adjoint
from suspensionlab.agents.apg.closed_loop import F_MG, F_UWA, CarMatrices, monomials
from suspensionlab.agents.apg.config import preset
from suspensionlab.agents.apg.policy_net import PreviewActor, input_map
from suspensionlab.agents.apg.trainer import CELLS, APGTrainer, cells_score, heights_of, values
from suspensionlab.common.numbers import seed_statistics
from suspensionlab.common.validation import InputError
from suspensionlab.evaluation.protocols import Scenario
from suspensionlab.evaluation.runner import baseline, evaluate
from suspensionlab.roads.paper import MULTIHUMP_STARTS, paper_hump_road, paper_iso_road
from suspensionlab.roads.seeds import validation_seeds
from suspensionlab.rollout import observations
from suspensionlab.vehicle.linear import linear_plant
from suspensionlab.vehicle.nonlinear import Nonlinearities
from suspensionlab.vehicle.params import PAPER, QuarterCarParams
from suspensionlab.vehicle.quarter_car import derivative

CAR = CarMatrices.of(PAPER, 0.01)
LAYOUT = observations.layout


def test_car_matrices_are_the_linear_plant():
    """A₀, E_K, E_C, b are `linear_plant`'s, bit for bit, and what `derivative` gives read
    by hand at unit vectors to 1e-12; the plants the adjoint cannot take are refused."""
    plant = linear_plant(PAPER)
    for got, want in ((CAR.A0, plant.A0), (CAR.EK, plant.AK[0]), (CAR.EC, plant.AC[0]),
                      (CAR.b, plant.B_road[:, 0])):
        np.testing.assert_array_equal(got.numpy(), want)
    p = PAPER

    def f(s, K, C, f_r):
        return np.array(derivative(*s, K, C, f_r, p.m_b, p.m_w, p.k_w, p.c_w))

    eye, zero = np.eye(4), np.zeros(4)

    def mat(K, C):
        return np.stack([f(eye[i], K, C, 0.0) - f(zero, K, C, 0.0) for i in range(4)], 1)

    A0 = mat(0.0, 0.0)
    for got, want in ((CAR.A0, A0), (CAR.EK, mat(1.0, 0.0) - A0), (CAR.EC, mat(0.0, 1.0) - A0),
                      (CAR.b, f(zero, 0.0, 0.0, 1.0))):
        np.testing.assert_allclose(got.numpy(), want, rtol=0, atol=1e-12)
    with pytest.raises(InputError, match="c_w"):
        CarMatrices.of(QuarterCarParams(c_w=300.0), 0.01)
    with pytest.raises(InputError, match="nonlinear"):
        CarMatrices.of(QuarterCarParams(nonlinear=Nonlinearities(bump_stop_gap=0.05)), 0.01)


def test_step_maps_are_the_rk4_map():
    """The polynomial step maps at a setting equal the RK4 map's Horner form there, and
    their derivative polynomials its central differences."""
    rng = np.random.default_rng(0)
    h, I4 = CAR.h, np.eye(4)
    A0, EK, EC, b = (t.numpy() for t in (CAR.A0, CAR.EK, CAR.EC, CAR.b))
    m = CAR.maps
    for K, C in zip(PAPER.k_b + rng.uniform(-2500, 5000, 4), PAPER.c_b + rng.uniform(-300, 600, 4),
                    strict=True):
        X = h * (A0 + K * EK + C * EC)
        P = I4 + X / 2 @ (I4 + X / 3 @ (I4 + X / 4))
        A2, A2A = X[2] / h, X[2] @ X / h**2
        want = np.concatenate([np.hstack([I4 + X @ P, (h * P @ b)[:, None]]).ravel(),
                               A2 / 2 + h / 8 * A2A, A2 / 2 - h / 8 * A2A, A2])
        F = monomials(np.array([C / m.C_s]), np.array([K / m.K_s])) @ m.coef
        np.testing.assert_allclose(F[0, F_MG], want[:20], rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(F[0, F_UWA], want[20:], rtol=1e-12,
                                   atol=1e-12 * np.abs(want[20:]).max())
        eps = 1e-4
        for axis, (dg, dk) in enumerate(((eps, 0.0), (0.0, eps))):
            hi, lo = (monomials(np.array([C / m.C_s + s * dg]), np.array([K / m.K_s + s * dk]))
                      @ m.coef for s in (1, -1))
            d = (monomials(np.array([C / m.C_s]), np.array([K / m.K_s]))[:, :10]
                 @ m.dcoef)[0, 32 * axis:32 * axis + 32]
            np.testing.assert_allclose(d, ((hi - lo) / (2 * eps))[0], rtol=1e-6,
                                       atol=1e-9 * np.abs(d).max())


def test_seed_statistics_and_the_trainers_values_are_the_seeds_definition():
    """mean and Q3 (numpy's 75th percentile, linear) of |x|: closed forms, and the
    trainer's `values` are them on each signal of a pass."""
    x = np.array([-1.0, 2.0, -3.0, 4.0, 5.0, -6.0, 7.0, 8.0])
    assert seed_statistics(x) == (4.5, pytest.approx(6.25, abs=1e-15))   # 1 + 0.75·7 = 6.25
    ep = adjoint.Pass(0.0, x.reshape(2, 4), 10 * x.reshape(2, 2, 2), -x.reshape(2, 4))
    assert values(ep) == {"mean_abs_v_b": 4.5, "q3_abs_v_b": 6.25, "mean_abs_a_b": 45.0,
                          "q3_abs_a_b": 62.5, "sampled_mean_abs_a_b": 4.5,
                          "sampled_q3_abs_a_b": 6.25}


def test_validation_is_what_evaluate_reports():
    """The trainer's validation changes, passive values and selection scores for an actor
    that acts are `evaluate`'s on the same roads (the validation seeds, the hump and the
    multi-hump over the validation episode) with the policy file's network in float64."""
    steps = 250
    trainer = APGTrainer(preset("apg", validation_roads=3, validation_steps=steps, steps=50,
                                iterations=1, hidden=(8,)), progress=False)
    with torch.no_grad():
        trainer.actor.linears()[-1].weight.mul_(100.0)          # far from passive
    change = trainer.validate()
    seeds = tuple(validation_seeds(3))
    common = dict(speed=1.0, steps=steps, dt=0.01, substeps=1)
    scs = [Scenario("iso_E", "ISO E", tuple(paper_iso_road("E", np.random.default_rng(s))
                                              for s in seeds), seeds=seeds, **common),
           Scenario("hump", "hump", (paper_hump_road(),), **common),
           Scenario("multihump", "multihump", (paper_hump_road(MULTIHUMP_STARTS),), **common)]
    passive = baseline("paper", scenario_list=scs)
    res = evaluate(trainer.policy().replace(obs_dtype="float64"), "paper", passive=passive)
    assert abs(res["iso_E"].change["mean_abs_v_b"]) > 5          # it acts
    ours = {}
    for r, prefix in zip(res.results, ("", "hump_", "multihump_"), strict=True):
        sc = r.scenario.name
        for m in CELLS:
            assert trainer.validation_passive[sc][m] == pytest.approx(
                r.passive_metrics[m], rel=1e-9), (sc, m)
            ours[f"{prefix}{m}"] = r.change[m]
            assert change[f"{prefix}{m}"] == pytest.approx(r.change[m], abs=1e-7), (sc, m)
    c = trainer.config
    assert c.select_on == "objective" and c.w_sampled == 0
    assert trainer.score(change) == pytest.approx(
        -(c.w_v * ours["mean_abs_v_b"] + c.w_a * ours["mean_abs_a_b"]), abs=1e-7)
    assert cells_score(change, humps=True) == pytest.approx(cells_score(ours, humps=True),
                                                            abs=1e-9)


def _permuted_layout(name, n_states=4, n_corners=1):
    """`observations.layout` with the road's columns first: x_r, ẋ_r, the preview, state."""
    lay = LAYOUT(name, n_states, n_corners)
    order = ["x_r", "v_r", *(["preview"] if "preview" in lay else []), "state"]
    out, start = {}, 0
    for block in order:
        width = lay[block].stop - lay[block].start
        out[block] = slice(start, start + width)
        start += width
    return out


@pytest.mark.parametrize("obs", ["state", "state-preview:7"])
def test_adjoint_takes_its_columns_from_the_layout(monkeypatch, obs):
    """The adjoint places s, x_r, ẋ_r and the preview where `observations.layout` says:
    with a permuted layout and the input map's columns permuted alike, the pass (loss,
    gradient) is the same, the input map follows; and its road columns are
    `observations.build`'s."""
    actor = PreviewActor(obs, (8,), preset("apg").scales, torch.Generator().manual_seed(3),
                         init_gain=3.0)
    H = heights_of([paper_iso_road("E", np.random.default_rng(9))], 60,
                   observations.preview_length(obs)).numpy()
    layers = [(m.weight.detach().numpy(), m.bias.detach().numpy()) for m in actor.linears()]
    T = actor.T.numpy()
    want = adjoint.run(layers, T, H, obs, CAR, 60, 1.0, 0.3)
    lay = observations.layout(obs)
    road = adjoint.road_features(H, obs, np.eye(T.shape[1]), 60, 0.01)
    for k in (0, 1, 30):
        sig = observations.Signals(
            state=np.zeros((1, 4)), v_b=None, v_w=None, deflection=None, a_b=None,
            x_r=H[:, k:k + 1], v_r=(H[:, k:k + 1] - H[:, max(k - 1, 0):max(k - 1, 0) + 1]) / 0.01,
            prev_v_b=None, prev_v_w=None, prev_v_r=None,
            preview=(H[:, None, k + 1:k + 1 + lay["preview"].stop - lay["preview"].start]
                     - H[:, None, k:k + 1]) if "preview" in lay else None)
        np.testing.assert_allclose(road[k], observations.build(obs, sig), rtol=0, atol=1e-15)
    new = _permuted_layout(obs)
    T_new = np.zeros_like(T)
    for block, cols in lay.items():
        T_new[:, new[block]] = T[:, cols]
    monkeypatch.setattr(observations, "layout", _permuted_layout)
    np.testing.assert_array_equal(input_map(obs, preset("apg").scales), T_new)  # follows too
    got = adjoint.run(layers, T_new, H, obs, CAR, 60, 1.0, 0.3)
    assert got.loss == pytest.approx(want.loss, rel=1e-12)
    for (gw, gb), (ww, wb) in zip(got.grads, want.grads, strict=True):
        np.testing.assert_allclose(gw, ww, rtol=1e-10, atol=1e-12 * np.abs(ww).max())
        np.testing.assert_allclose(gb, wb, rtol=1e-10, atol=1e-12 * np.abs(wb).max())
