"""Sensor models (`suspensionlab.actuation.sensors`) in the one closed loop.

The ideal spec is no sensor at all (bit for bit as without); the same seed gives the
same noise; the noise's sample mean and standard deviation match σ within the stated
sampling tolerance; quantisation is exactly q·round(x/q); a delay of d steps returns
exactly the observation of d steps earlier; an open-loop controller's record (so every
metric) does not change with sensor errors; the single and the vector env agree with
noise on; bad settings raise a one-line InputError naming the field.
"""

import numpy as np
import pytest

from suspensionlab.actuation import SensorModel
from suspensionlab.common.validation import InputError
from suspensionlab.controllers.registry import make_controller
from suspensionlab.envs import EnvConfig, SuspensionEnv, SuspensionVectorEnv
from suspensionlab.evaluation.metrics import metrics
from suspensionlab.roads.paper import paper_iso_road
from suspensionlab.rollout import simulate
from suspensionlab.rollout.simulate import observation_rms

STEPS = 200


def _roads(k=3):
    return [paper_iso_road("E", np.random.default_rng(s)) for s in range(k)]


class Recorder:
    """Passive settings (open loop), recording every observation it is shown."""

    name, observation = "recorder", "paper"

    def reset(self, n, rng=None):
        self.seen = []

    def act(self, obs):
        self.seen.append(np.array(obs))
        return np.zeros((len(obs), 2))


def _seen(sensors=None, roads=None):
    rec = Recorder()
    record = simulate(None, roads or _roads(), rec, steps=STEPS, sensors=sensors)
    return np.stack(rec.seen, axis=1), record        # (K, T, d)


def test_ideal_spec_builds_nothing_and_changes_nothing():
    assert SensorModel().build(3, 6, 10) is None
    assert SensorModel(noise=(0.0,) * 6, bias=0, quantum=0.0, delay=0).ideal
    sky = make_controller("skyhook")
    a = simulate(None, _roads(), sky, steps=STEPS)
    b = simulate(None, _roads(), sky, steps=STEPS, sensors=SensorModel())
    for name in a.signals:
        assert np.array_equal(a.signals[name], b.signals[name]), name
    assert np.array_equal(a.rewards, b.rewards)


def test_same_seed_same_noise_other_seed_other_noise():
    spec = SensorModel(noise=0.01, seed=7)
    x, _ = _seen(spec)
    y, _ = _seen(SensorModel(noise=0.01, seed=7))
    z, _ = _seen(SensorModel(noise=0.01, seed=8))
    assert np.array_equal(x, y)
    assert not np.allclose(x, z)


def test_noise_statistics():
    # Zero true observation: the reading is σ·ε. With N = 3 × 2001 × 4 draws per column the
    # sample mean's standard error is σ/√N (bounded at 5 of them) and the sample std's
    # relative standard error ≈ 1/√(2N) (bounded at 5 of them: 2.3 %).
    sigma = np.array([0.5, 2.0, 1e-3, 0.1])
    s = SensorModel(noise=tuple(sigma), seed=3).build(3, 4, 2000)
    s.reset(np.arange(3))
    zeros = np.zeros((3, 4))
    reads = np.stack([s.read(zeros, np.full(3, t), slice(None)) for t in range(2001)])
    assert reads.shape == (2001, 3, 4)
    n = reads.shape[0] * reads.shape[1]
    flat = reads.reshape(n, 4)
    assert np.all(np.abs(flat.mean(axis=0)) < 5 * sigma / np.sqrt(n))
    assert np.all(np.abs(flat.std(axis=0) / sigma - 1) < 5 / np.sqrt(2 * n))
    # columns and instants are independent: correlation of neighbours below 5/√N
    c = np.corrcoef(flat[:-1, 0], flat[1:, 0])[0, 1]
    assert abs(c) < 5 / np.sqrt(n)


def test_bias_and_quantisation_are_exact():
    x, _ = _seen()
    q = (0.01, 0.05, 0.02, 0.01, 0.05, 0.02)
    b = (0.003, -0.1, 0.0, 0.003, -0.1, 0.0)
    y, _ = _seen(SensorModel(bias=b, quantum=q))
    expected = np.round((x + np.array(b)) / np.array(q)) * np.array(q)
    assert np.array_equal(y, expected)
    # a zero step leaves its column unquantised
    z, _ = _seen(SensorModel(quantum=(0.0, 0.05, 0, 0, 0, 0)))
    assert np.array_equal(z[..., 0], x[..., 0])
    assert np.array_equal(z[..., 1], np.round(x[..., 1] / 0.05) * 0.05)


@pytest.mark.parametrize("d", [1, 3])
def test_delay_returns_the_observation_of_d_steps_earlier(d):
    x, _ = _seen()
    y, _ = _seen(SensorModel(delay=d))
    assert np.array_equal(y[:, d:], x[:, :-d])
    assert np.array_equal(y[:, :d], np.repeat(x[:, :1], d, axis=1))   # at rest: the first


def test_open_loop_metrics_do_not_change_with_sensor_errors():
    _, a = _seen()
    _, b = _seen(SensorModel(noise=0.05, bias=0.01, quantum=0.01, delay=2))
    for name in a.signals:
        assert np.array_equal(a.signals[name], b.signals[name]), name
    assert metrics(a) == metrics(b)


def test_closed_loop_feels_the_noise_and_relative_noise_scales_rms():
    roads = _roads()
    rms = observation_rms(None, roads, steps=STEPS)
    assert rms.shape == (6,) and np.all(rms > 0)
    spec = SensorModel.relative(0.03, rms)
    assert spec.noise == pytest.approx(tuple(0.03 * rms), rel=1e-15)
    sky = make_controller("skyhook")
    a = simulate(None, roads, sky, steps=STEPS)
    b = simulate(None, roads, sky, steps=STEPS, sensors=spec)
    assert not np.array_equal(a.v_b, b.v_b)


def test_preview_block_passes_through():
    class Preview(Recorder):
        observation = "preview:3"

    rec = Preview()
    simulate(None, _roads(), rec, steps=20, sensors=SensorModel(noise=0.1))
    clean = Preview()
    simulate(None, _roads(), clean, steps=20)
    a, b = np.stack(rec.seen), np.stack(clean.seen)
    assert np.array_equal(a[..., 6:], b[..., 6:])
    assert not np.allclose(a[..., :6], b[..., :6])


def test_single_and_vector_env_agree_with_sensor_noise():
    kw = dict(sensor_noise=0.02, sensor_delay=1, sensor_quantum=0.001, max_steps=30)
    venv = SuspensionVectorEnv(2, **kw)
    obs_v, _ = venv.reset(seed=11)
    envs = [SuspensionEnv(**kw) for _ in range(2)]
    obs_s = [e.reset(seed=11 + i)[0] for i, e in enumerate(envs)]
    assert np.array_equal(obs_v, np.stack(obs_s))
    for _ in range(10):
        a = np.full((2, 2), -0.2)
        ov = venv.step(a)[0]
        os_ = np.stack([e.step(a[0])[0] for e in envs])
        assert np.array_equal(ov, os_)
    clean = SuspensionEnv(max_steps=30)
    assert not np.array_equal(clean.reset(seed=11)[0], envs[0].reset(seed=11)[0])


def test_default_env_fields_are_the_ideal_sensor():
    a, b = SuspensionEnv(max_steps=20), SuspensionEnv(max_steps=20, sensor_noise=0.0,
                                                       sensor_delay=0)
    oa, ob = a.reset(seed=5)[0], b.reset(seed=5)[0]
    assert np.array_equal(oa, ob)
    for _ in range(20):
        assert np.array_equal(a.step(np.array([0.5, -0.5]))[0], b.step(np.array([0.5, -0.5]))[0])


@pytest.mark.parametrize("field, value, word", [
    ("sensor_noise", -0.1, "sensor_noise"), ("sensor_noise", float("nan"), "sensor_noise"),
    ("sensor_delay", -1, "sensor_delay"), ("sensor_delay", 1.5, "sensor_delay"),
    ("sensor_quantum", -0.01, "sensor_quantum"), ("sensor_bias", float("inf"), "sensor_bias"),
    ("sensor_noise", (0.1, 0.1), "one per measured"),
])
def test_bad_settings_raise_one_line_input_errors(field, value, word):
    with pytest.raises(InputError, match=word) as exc:
        EnvConfig(**{field: value})
    assert "\n" not in str(exc.value)


def test_bad_spec_raises():
    with pytest.raises(InputError, match="noise"):
        SensorModel(noise=-1)
    with pytest.raises(InputError, match="delay"):
        SensorModel(delay=True)
    with pytest.raises(InputError, match="seed"):
        SensorModel(seed=-3)
    with pytest.raises(InputError, match="fraction"):
        SensorModel.relative(-0.01, [1.0])
