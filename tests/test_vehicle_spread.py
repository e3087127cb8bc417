"""Parameter spread: seeded draws, their distribution, per-car parameters in the kernel
equal to a fresh car with those parameters, bad widths."""

import dataclasses

import numpy as np
import pytest
from scipy import stats

from suspensionlab.common.validation import InputError
from suspensionlab.envs import SuspensionEnv, SuspensionVectorEnv
from suspensionlab.envs.config import HALF_ENV, EnvConfig
from suspensionlab.vehicle.nonlinear import STOPS_AND_LIFT_OFF
from suspensionlab.vehicle.params import PAPER
from suspensionlab.vehicle.spread import NAMED, ParameterSpread, spread_from_spec

CFG = EnvConfig(roads=("iso:C",), max_steps=40, spread="payload+tyre+damper-wear")


def test_named_spreads_combine_and_none_is_off():
    s = spread_from_spec("payload+tyre+damper-wear")
    assert s == ParameterSpread(payload=0.3, tyre=0.15, damper_wear=0.4)
    assert spread_from_spec("payload") == NAMED["payload"]
    assert spread_from_spec("none") is None and spread_from_spec(None) is None
    assert spread_from_spec({"tyre": 0.1}) == ParameterSpread(tyre=0.1)
    assert EnvConfig().spread is None and CFG.spread == s


def test_draws_follow_the_stated_distributions():
    """20000 draws: m_b/m_b0 ~ U(0.7, 1.3), k_w/k_w0 ~ U(0.85, 1.15), c_b/c_b0 ~ U(0.6, 1),
    independent (Kolmogorov–Smirnov p > 1e-3 each, |correlation| < 0.03)."""
    spread = CFG.spread
    rng = np.random.default_rng(7)
    f = np.array([spread.factors(rng) for _ in range(20000)])
    for col, (lo, hi) in enumerate(((0.7, 1.3), (0.85, 1.15), (0.6, 1.0))):
        assert lo <= f[:, col].min() and f[:, col].max() <= hi
        assert stats.kstest(f[:, col], stats.uniform(lo, hi - lo).cdf).pvalue > 1e-3
    c = np.corrcoef(f.T)
    assert np.abs(c[np.triu_indices(3, 1)]).max() < 0.03
    car = spread.draw(PAPER, np.random.default_rng(7))
    f0 = spread.factors(np.random.default_rng(7))
    assert (car.m_b, car.k_w, car.c_b) == (PAPER.m_b * f0[0], PAPER.k_w * f0[1],
                                           PAPER.c_b * f0[2])
    assert (car.k_b, car.m_w, car.c_w) == (PAPER.k_b, PAPER.m_w, PAPER.c_w)


def test_same_seed_same_draws_per_episode():
    a, b = SuspensionVectorEnv(3, CFG), SuspensionVectorEnv(3, CFG)
    ia = a.reset(seed=11)[1]
    ib = b.reset(seed=11)[1]
    for key in ("m_b", "k_w", "c_b"):
        assert np.array_equal(ia[key], ib[key]) and len(set(ia[key])) == 3
    ic = SuspensionVectorEnv(3, CFG).reset(seed=12)[1]
    assert not np.array_equal(ia["m_b"], ic["m_b"])
    assert "m_b" not in SuspensionEnv(config=dataclasses.replace(CFG, spread=None)).reset(
        seed=11)[1]


@pytest.mark.parametrize("nonlinear", [False, True])
def test_a_car_with_drawn_params_equals_a_fresh_car_with_those_params(nonlinear):
    """Sub-env i of a vector env with a spread against a single env whose params are the
    drawn ones (no spread), same seed: the same road, every observation and reward equal,
    exactly; across an autoreset (a second episode, new draws) too."""
    cfg = CFG if not nonlinear else dataclasses.replace(
        CFG, params=dataclasses.replace(PAPER, nonlinear=STOPS_AND_LIFT_OFF))
    n, steps = 3, 50
    vec = SuspensionVectorEnv(n, cfg)
    _, info = vec.reset(seed=3)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, n, 2)).astype(np.float32)
    obs, rew = [], []
    for k in range(steps):
        o, r, *_ = vec.step(actions[k])
        obs.append(o)
        rew.append(r)
    for i in range(n):
        drawn = dataclasses.replace(cfg.params, m_b=float(info["m_b"][i]),
                                    k_w=float(info["k_w"][i]), c_b=float(info["c_b"][i]))
        env = SuspensionEnv(config=dataclasses.replace(cfg, spread=None, params=drawn))
        env.reset(seed=3 + i)
        for k in range(cfg.max_steps):
            o, r, *_ = env.step(actions[k, i])
            assert np.array_equal(o, obs[k][i]) and r == rew[k][i], (i, k)


@pytest.mark.parametrize("spread, field", [
    ({"payload": 1.0}, "spread.payload"), ({"tyre": -0.1}, "spread.tyre"),
    ({"damper_wear": 0.7}, "spread.damper_wear"),     # c_b·0.3 < −c_a_min = 600 N·s/m
    ("payload+boot", "spread"), ({"mass": 0.1}, "spread"),
])
def test_bad_spreads_name_the_field(spread, field):
    with pytest.raises(InputError, match=field.replace(".", r"\.")):
        EnvConfig(spread=spread)


def test_a_half_car_env_with_spread_nonlinear_terms_and_force_actuator():
    """HalfCar's vector env with the three plant features: the action is one force per
    axle, the reset info has the drawn car (m_s and I_y by one factor), the step info the
    per-corner lift-off and bump-stop flags; sub-env i equals a single env whose params are
    the drawn ones (no spread), exactly."""
    params = dataclasses.replace(HALF_ENV.params, nonlinear=STOPS_AND_LIFT_OFF)
    cfg = dataclasses.replace(HALF_ENV, params=params, spread="payload+tyre+damper-wear",
                              actuator_force_max=1500.0, max_steps=30, roads=("iso:D",))
    n = 2
    vec = SuspensionVectorEnv(n, cfg)
    assert vec.single_action_space.shape == (2,)
    _, info = vec.reset(seed=5)
    f = info["m_s"] / params.m_s
    np.testing.assert_allclose(info["I_y"] / params.I_y, f, rtol=1e-15)
    assert np.all(np.abs(f - 1) <= 0.3) and f[0] != f[1]
    actions = np.random.default_rng(1).uniform(-1, 1, (cfg.max_steps, n, 2)).astype(np.float32)
    obs = []
    for k in range(cfg.max_steps):
        o, _, _, _, step_info = vec.step(actions[k])
        obs.append(o)
    assert step_info["lift_off"].shape == (n, 2) and step_info["u"].shape == (n, 2)
    for i in range(n):
        drawn = dataclasses.replace(params, **{k: float(info[k][i]) for k in
                                               ("m_s", "I_y", "k_tf", "k_tr", "c_sf", "c_sr")})
        env = SuspensionEnv(config=dataclasses.replace(cfg, spread=None, params=drawn))
        env.reset(seed=5 + i)
        for k in range(cfg.max_steps):
            o, *_ = env.step(actions[k, i])
            assert np.array_equal(o, obs[k][i]), (i, k)
    with pytest.raises(InputError, match="spread.damper_wear"):
        dataclasses.replace(HALF_ENV, spread={"damper_wear": 0.9})    # c_s·0.1 < 600
