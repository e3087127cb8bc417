"""The comfort reward on the half and full car and the trainer that trains with it.

The reward of each step is recomputed here from the env's own outputs (its info), without
the library's reward code: the seat's vertical acceleration through Wk and the pitch and
roll accelerations through We (scipy's offline `sosfilt` over the whole sequence), combined
with ISO 2631-1's axis factors 0.4 (pitch) and 0.63 (roll), the worst corner's travel and
tyre-load hinges and the corners' mean quadratic travel at the end of the step (the start
of the next step, the next info).
"""

import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

from suspensionlab.agents.ddpg.presets import DDPGConfig, preset
from suspensionlab.agents.ddpg.trainer import Trainer
from suspensionlab.common.validation import InputError
from suspensionlab.envs import RewardConfig
from suspensionlab.rollout.iso2631 import we_response, we_sos, wk_sos

W_C, LIMIT, W_TRAVEL, W_TRAVEL2, W_TYRE = 0.3, 0.004, 0.7, 0.5, 2.0
STEPS = 60


def _expected(infos: list[dict], static: np.ndarray, fs: float) -> np.ndarray:
    """Rewards of steps 0 … len(infos) − 2 from the infos (module docstring)."""
    a_z = np.array([i["a_seat"] for i in infos])
    a_wz = signal.sosfilt(wk_sos(fs), a_z)
    total = a_wz**2
    for key, factor in (("a_pitch", 0.4), ("a_roll", 0.63)):
        if key in infos[0]:
            a = np.array([i[key] for i in infos])
            total = total + (factor * signal.sosfilt(we_sos(fs), a)) ** 2
    defl = np.array([i["deflection"] for i in infos])[1:]          # (T − 1, C)
    tyre = np.array([i["tyre_force"] for i in infos])[1:]
    travel = np.max(np.maximum(np.abs(defl) - LIMIT, 0.0), axis=1) / LIMIT
    quad = np.mean((defl / LIMIT) ** 2, axis=1)
    load = np.max(np.maximum(np.abs(tyre) - static, 0.0) / static, axis=1)
    terms = {"travel": travel, "tyre": load}
    r = -(W_C * np.sqrt(total[:-1]) + W_TRAVEL * travel + W_TRAVEL2 * quad + W_TYRE * load)
    return r, terms


def _config(name: str, **kw) -> DDPGConfig:
    return preset(name, reward="comfort", w_c=W_C, travel_limit=LIMIT, w_travel=W_TRAVEL,
                  w_travel2=W_TRAVEL2, w_tyre=W_TYRE, select_on="comfort", envs=2,
                  steps=STEPS, episodes=2, validation_roads=2, batch_size=32,
                  learning_starts=32, buffer_size=1000, checkpoint_every=1, minutes=None,
                  env={"roads": ("iso:E",), "speed": 30.0, "stroke": None}, **kw)


def test_we_sos_is_we():
    """The stepped rotational weighting is We: within 0.1 dB of the analog We to 5 Hz and
    0.35 dB at 10 Hz (the bilinear warping at fs = 100 Hz; measured 0.07 and 0.29 dB)."""
    f = np.array([0.5, 1.0, 2.0, 5.0, 10.0])
    _, h = signal.sosfreqz(we_sos(100.0), worN=f, fs=100.0)
    err = np.abs(20 * np.log10(np.abs(h) / np.abs(we_response(f))))
    assert np.all(err[:4] < 0.1) and err[4] < 0.35


@pytest.mark.parametrize("name, corners", [("fast-half", 2), ("fast-full", 4)])
def test_trainer_env_reward_is_the_comfort_definition(name, corners):
    trainer = Trainer(_config(name), progress=False, tensorboard=False)
    env = trainer.env
    assert env.unwrapped.config.reward == RewardConfig(
        "comfort", w_c=W_C, travel_limit=LIMIT, w_travel=W_TRAVEL, w_travel2=W_TRAVEL2,
        w_tyre=W_TYRE)
    assert trainer.action_dim == 2 * corners
    env.reset(seed=3)
    rng = np.random.default_rng(4)
    rewards, infos = [], []
    for t in range(STEPS):
        _, r, term, trunc, info = env.step(rng.uniform(-1, 1, (2, trainer.action_dim)))
        assert not term.any() and trunc.all() == (t == STEPS - 1)
        rewards.append(r)
        infos.append(info)
    static = np.asarray(env.unwrapped.config.vehicle.static_tyre_load)
    for car in range(2):
        mine = [{k: np.asarray(v)[car] for k, v in i.items() if not k.startswith("_")}
                for i in infos]
        expected, terms = _expected(mine, static, 100.0)
        assert np.any(terms["travel"] > 0)             # the hinges are exercised
        assert np.any(terms["tyre"] > 0)
        np.testing.assert_allclose(np.array(rewards)[:-1, car], expected, rtol=1e-9,
                                   atol=1e-12)


@pytest.mark.parametrize("name", ["fast-half", "fast-full"])
def test_tiny_comfort_training_run(name, tmp_path):
    result = Trainer(_config(name), tmp_path / "run", progress=False,
                     tensorboard=False).train()
    assert result.episodes == 2 and result.env_steps == 2 * 2 * STEPS
    assert result.grad_steps > 0
    assert set(result.best_metrics) >= {"seat", "deflection"}
    assert result.best_score == pytest.approx(-result.best_metrics["seat"]
                                              - max(0.0, result.best_metrics["deflection"]))
    assert result.policy.act(np.zeros((1, 6 * (2 if name == "fast-half" else 4)))).shape == (
        1, 4 if name == "fast-half" else 8)


@pytest.mark.parametrize("field, value", [("w_travel2", -1.0), ("w_c", float("nan")),
                                          ("travel_limit", 0.0), ("w_tyre", "big"),
                                          ("reward", "smooth"), ("select_on", "seat")])
def test_bad_reward_fields(field, value):
    with pytest.raises(InputError, match=field):
        DDPGConfig(**{field: value})


def test_cli_bad_reward_field_is_one_line():
    proc = subprocess.run([sys.executable, "-m", "suspensionlab", "train", "--preset",
                           "fast-full", "--set", "w_travel2=-2", "--out", "unused"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "w_travel2" in proc.stderr
