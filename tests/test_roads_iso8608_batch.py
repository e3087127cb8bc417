"""Batched ISO 8608 roads (IsoLines): the same roads, to the bit, as iso8608_road one by one."""

import numpy as np
import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.envs import EnvConfig
from suspensionlab.envs.episode_roads import MIN_ROAD_LENGTH, draw_episodes
from suspensionlab.roads import iso8608, iso8608_road, road_from_spec
from suspensionlab.roads.iso8608 import IsoLines, iso8608_roads

CASES = [
    ("C", 200.0, 0.05, (0.01, 10.0)),      # the ISO env's roads; the band reaches Nyquist
    ("E", 123.45, 0.05, (0.01, 10.0)),     # odd number of intervals
    (4.2e-5, 77.0, 0.1, (0.05, 2.0)),      # G_d(n0) as a number, a band inside Nyquist
]


def _rngs(seed, k):
    return [np.random.default_rng([seed, i]) for i in range(k)]


@pytest.mark.parametrize("road_class, length, dx, band", CASES)
def test_batched_roads_equal_single_roads_bit_for_bit(road_class, length, dx, band, monkeypatch):
    monkeypatch.setattr(iso8608, "BATCH_ROWS", 3)         # several FFT batches, a short last one
    k = 8
    batch = iso8608_roads(road_class, length, _rngs(1, k), dx, band)
    single = [iso8608_road(road_class, length, rng, dx, band) for rng in _rngs(1, k)]
    assert len(batch) == k
    for a, b in zip(batch, single, strict=True):
        assert a.name == b.name
        np.testing.assert_array_equal(a.distance, b.distance)
        np.testing.assert_array_equal(a.height, b.height)
    assert not np.array_equal(batch[0].height, batch[1].height)


def test_phases_are_one_draw_per_road_and_checked():
    lines = IsoLines("C", 200.0)
    r1, r2 = np.random.default_rng(5), np.random.default_rng(5)
    ph = lines.draw_phases(r1)
    iso8608_road("C", 200.0, r2)
    assert r1.bit_generator.state == r2.bit_generator.state     # the same draws consumed
    assert ph.shape == lines.k.shape
    np.testing.assert_array_equal(lines.heights(ph)[0], iso8608_road(
        "C", 200.0, np.random.default_rng(5)).height)
    with pytest.raises(InputError, match="phases"):
        lines.heights(np.zeros((2, 3)))
    with pytest.raises(InputError, match="rng"):
        lines.draw_phases(5)
    assert iso8608_roads("C", 200.0, []) == []


@pytest.mark.parametrize("overrides", [
    {},                                                         # B, C, D at 20 m/s
    {"roads": ("iso:B", "iso:4e-5", "bump"), "speed": (15.0, 25.0), "observation": "preview:2"},
    {"roads": ("iso:C", "paper:E"), "speed": 1.0, "max_steps": 500},     # both batches
])
def test_episode_roads_are_the_roads_drawn_one_by_one(overrides):
    """draw_episodes batches the ISO roads; each env's road and Generator state are those of
    the one-by-one path (spec, speed, then road_from_spec with the same Generator)."""
    config = EnvConfig(**overrides)
    n_ahead = 2 if "observation" in overrides else 0     # preview:2 looks 2 steps ahead
    k = 12
    roads, speeds = draw_episodes(config, _rngs(9, k), n_ahead=n_ahead)
    lo, hi = config.speed_range
    for i, rng in enumerate(_rngs(9, k)):
        specs = config.roads
        spec = specs[int(rng.integers(len(specs)))] if len(specs) > 1 else specs[0]
        speed = float(rng.uniform(lo, hi)) if hi > lo else lo
        assert speeds[i] == speed
        if not spec.startswith("iso:"):
            continue
        length = max(speed * config.dt * (config.max_steps + n_ahead), MIN_ROAD_LENGTH)
        ref = road_from_spec(spec, rng, length=length)
        assert roads[i].name == ref.name
        np.testing.assert_array_equal(roads[i].distance, ref.distance)
        np.testing.assert_array_equal(roads[i].height, ref.height)


def _reference_heights(lines, phases):
    """The construction before the one-pass spectrum: numpy phasors, then the FFT."""
    n_int, k, a = lines.n_int, lines.k, lines.amplitude
    c, s = iso8608._unit_phasors(phases)
    spectrum = np.zeros((phases.shape[0], n_int // 2 + 1), dtype=np.complex128)
    spectrum.real[:, k[0]:k[-1] + 1] = 0.5 * n_int * a * c
    spectrum.imag[:, k[0]:k[-1] + 1] = 0.5 * n_int * a * s
    if n_int % 2 == 0 and k[-1] == n_int // 2:
        spectrum[:, -1] = n_int * a[-1] * c[:, -1]
    z = np.fft.irfft(spectrum, n=n_int, axis=1)
    return np.concatenate([z, z[:, :1]], axis=1)


@pytest.mark.parametrize("road_class, length, dx, band", CASES)
def test_one_pass_spectrum_and_threads_give_the_reference_heights(road_class, length, dx,
                                                                  band, monkeypatch):
    monkeypatch.setattr(iso8608, "BATCH_ROWS", 4)         # several batches per thread
    lines = IsoLines(road_class, length, dx, band)
    rngs = _rngs(3, 11)
    phases = np.stack([lines.draw_phases(r) for r in rngs])
    ref = _reference_heights(lines, phases)
    np.testing.assert_array_equal(lines.heights(phases), ref)
    out = np.empty_like(ref)
    iso8608._fft_rows_threaded(phases, lines.k, lines.amplitude, lines.n_int, out)
    np.testing.assert_array_equal(out, ref)
    many = lines.draw_many(_rngs(3, 11))                  # one array, the same draws
    np.testing.assert_array_equal(many, phases)


def test_a_shared_generator_serves_its_envs_in_order():
    """One Generator for all envs (the trainer's road stream): each env's spec, speed and
    road in turn, as drawn one by one."""
    config = EnvConfig()
    roads, speeds = draw_episodes(config, [np.random.default_rng(4)] * 5)
    rng = np.random.default_rng(4)
    for i in range(5):
        spec = config.roads[int(rng.integers(len(config.roads)))]
        assert speeds[i] == config.speed_range[0]
        ref = road_from_spec(spec, rng, length=max(speeds[i] * config.episode_time,
                                                   MIN_ROAD_LENGTH))
        np.testing.assert_array_equal(roads[i].height, ref.height)


def test_vector_env_generators_are_gymnasiums():
    from gymnasium.utils import seeding

    from suspensionlab.envs.vector_env import _np_random
    for seed in (0, 7, 2**40):
        a, b = _np_random(seed), seeding.np_random(seed)[0]
        assert a.bit_generator.state == b.bit_generator.state
    with pytest.raises(Exception, match="greater or equal to zero"):
        _np_random(-1)


def test_threaded_heights_in_a_forked_child(monkeypatch):
    """The FFT's thread pool is per process: a child forked after the parent used it makes
    its own instead of waiting on threads it does not have."""
    import multiprocessing as mp

    if "fork" not in mp.get_all_start_methods():
        pytest.skip("no fork on this platform")
    lines = IsoLines("C", 20.0)
    phases = lines.draw_many(_rngs(2, 3))
    out = np.empty((3, lines.n_int + 1))
    iso8608._fft_rows_threaded(phases, lines.k, lines.amplitude, lines.n_int, out)
    with mp.get_context("fork").Pool(1) as pool:
        child = pool.apply_async(_child_heights, (phases,)).get(timeout=60)
    np.testing.assert_array_equal(child, out)


def _child_heights(phases):
    lines = IsoLines("C", 20.0)
    out = np.empty((phases.shape[0], lines.n_int + 1))
    iso8608._fft_rows_threaded(phases, lines.k, lines.amplitude, lines.n_int, out)
    return out
