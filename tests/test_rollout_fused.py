"""The fused one-pass step (`rollout.fused`) against the general path of `Rollout.step`:
the same transitions to the bit, autoresets, road refills and terminations included."""

from dataclasses import replace

import numpy as np
import pytest

from suspensionlab.envs import SuspensionVectorEnv
from suspensionlab.rollout.engine import NON_FINITE, STROKE
from suspensionlab.vehicle import PAPER
from suspensionlab.vehicle.threads import ENV_VAR


def _pair(config, n, **kw):
    fast, general = SuspensionVectorEnv(n, config, **kw), SuspensionVectorEnv(n, config, **kw)
    assert fast._batch.loop.fused
    general._batch.loop.fused = False
    return fast, general


def _equal(x, y):
    """x and y equal to the bit: arrays (of the same dtype), dicts of them, object arrays."""
    if isinstance(x, dict):
        assert list(x) == list(y)
        for key in x:
            _equal(x[key], y[key])
    elif isinstance(x, np.ndarray) and x.dtype == object and x.size and not isinstance(
            x.flat[0], str):
        for u, v in zip(x.flat, y.flat, strict=True):
            _equal(u, v)
    elif isinstance(x, np.ndarray):
        assert x.dtype == y.dtype
        np.testing.assert_array_equal(x, y)
    else:
        assert x == y or (x is None and y is None)


def _same(a, b):
    for x, y in zip(a, b, strict=True):
        _equal(x, y)


@pytest.mark.parametrize("config, n, threads, kw, steps", [
    # the seed's env: 3 episodes with NEXT_STEP autoresets, two threads over 5 blocks
    ("paper", 600, "2", {"max_steps": 40}, 125),
    # ISO: a short stroke ends episodes at different steps (per-car road rows), and
    # 260 steps of 10 sub-steps run past the 1024 held rows (refills)
    ("iso", 150, "1", {"max_steps": 120, "stroke": 0.012}, 260),
    # the road velocity felt through c_w, another reward, SAME_STEP autoreset
    ("iso", 150, "1", {"max_steps": 30, "reward": "velocity_acceleration",
                       "params": replace(PAPER, c_w=80.0), "autoreset_mode": "SameStep"}, 70),
])
def test_fused_step_equals_the_general_path(monkeypatch, config, n, threads, kw, steps):
    monkeypatch.setenv(ENV_VAR, threads)
    fast, general = _pair(config, n, **kw)
    (o1, i1), (o2, i2) = fast.reset(seed=5), general.reset(seed=5)
    _same((o1, i1), (o2, i2))
    rng = np.random.default_rng(0)
    reasons = set()
    for k in range(steps):
        if k == 50:                           # a car blows up: NON_FINITE on both paths
            for env in (fast, general):
                env._batch.loop.state[7, 0] = np.nan
        action = rng.uniform(-1.3, 1.3, (n, 2)).astype(np.float32 if k % 2 else np.float64)
        a, b = fast.step(action), general.step(action)
        _same(a, b)
        for info in (a[4], a[4].get("final_info", {})):      # SAME_STEP: in final_info
            if "termination_reason" in info:
                reasons.update(info["termination_reason"][a[2]].tolist())
    assert NON_FINITE in reasons
    if kw.get("stroke"):
        assert STROKE in reasons


def test_fused_step_refuses_what_the_general_path_refuses():
    fast, general = _pair("paper", 4)
    for env in (fast, general):
        env.reset(seed=0)
        bad = np.zeros((4, 2))
        bad[1, 1] = np.nan
        with pytest.raises(ValueError, match="non-finite"):
            env.step(bad)
        with pytest.raises(ValueError, match="shape"):
            env.step(np.zeros((3, 2)))


def test_fused_step_only_on_the_common_path():
    assert SuspensionVectorEnv(2, "iso")._batch.loop.fused
    for kw in ({"sensor_noise": 0.01}, {"observation": "extended"}, {"reward": "comfort"},
               {"actuator_lag": 0.01}, {"actuator_force_max": 1000.0}, {"spread": "payload"},
               {"observation": "preview:3"}):
        env = SuspensionVectorEnv(2, "iso", **kw)
        env.reset(seed=0)                     # a spread's parameters come with the reset
        assert not env._batch.loop.fused, kw
