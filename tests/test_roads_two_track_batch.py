"""Batched two-track ISO roads (TwoTrackLines): the same roads, to the bit, as the per-road
construction, and the envs' two-track episodes reproducible whatever the batch."""

import numpy as np
import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.envs import EnvConfig, SuspensionVectorEnv
from suspensionlab.envs.episode_roads import MIN_ROAD_LENGTH, draw_episodes
from suspensionlab.roads import iso8608_road, road_from_spec
from suspensionlab.roads import two_track as tt
from suspensionlab.roads.two_track import TwoTrackLines, iso8608_two_track, isotropic_coherence

CASES = [
    ("C", 200.0, 1.4, 0.05),       # the envs' iso2 roads (Nyquist line present)
    ("E", 123.45, 1.5, 0.05),      # odd number of intervals
    (4.2e-5, 77.0, 1.2, 0.01),     # G_d(n0) as a number, the APG roads' step
]


def _rngs(seed, k):
    return [np.random.default_rng([seed, i]) for i in range(k)]


def _per_road(road_class, length, rng, track, dx):
    """The per-road construction, written out: two `iso8608_road` draws, then the right
    track from 1-D transforms, Z_R = γ·Z_L + sqrt(1 − γ²)·Z_I (the module docstring)."""
    left = iso8608_road(road_class, length, rng, dx=dx)
    other = iso8608_road(road_class, length, rng, dx=dx)
    z_l, z_o = left.height[:-1], other.height[:-1]
    n = z_l.size
    gamma = isotropic_coherence(np.fft.rfftfreq(n, d=dx), track)
    z_r = np.fft.irfft(gamma * np.fft.rfft(z_l) + np.sqrt(1.0 - gamma**2) * np.fft.rfft(z_o),
                       n=n)
    return left.height, np.append(z_r, z_r[0])


@pytest.mark.parametrize("road_class, length, track, dx", CASES)
def test_batched_two_track_roads_equal_the_per_road_construction_bit_for_bit(
        road_class, length, track, dx, monkeypatch):
    monkeypatch.setattr(tt, "BATCH_ROWS", 3)             # several blocks, a short last one
    k = 7
    lines = TwoTrackLines(road_class, length, track, dx)
    z = lines.heights(lines.draw_many(_rngs(1, k)))
    threaded = np.empty_like(z)
    tt._two_track_rows_threaded(lines.draw_many(_rngs(1, k)), lines.lines, lines.gamma, lines.mix,
                                threaded)
    np.testing.assert_array_equal(threaded, z)
    for i, rng in enumerate(_rngs(1, k)):
        left, right = _per_road(road_class, length, rng, track, dx)
        np.testing.assert_array_equal(z[i, 0], left)
        np.testing.assert_array_equal(z[i, 1], right)
        one = iso8608_two_track(road_class, length, _rngs(1, k)[i], track, dx)
        np.testing.assert_array_equal(one.left.height, left)
        np.testing.assert_array_equal(one.right.height, right)
        np.testing.assert_array_equal(one.distance, lines.distance)
    assert one.name == f"{lines.name}:two-track" and one.right.name == f"{lines.name}:right"
    assert not np.array_equal(z[0, 1], z[1, 1]) and not np.array_equal(z[0, 0], z[0, 1])


def test_phases_are_the_two_draws_of_the_per_road_generator_and_checked():
    lines = TwoTrackLines("C", 200.0, 1.4)
    r1, r2 = np.random.default_rng(5), np.random.default_rng(5)
    ph = lines.draw_phases(r1)
    iso8608_two_track("C", 200.0, r2, track=1.4)
    assert r1.bit_generator.state == r2.bit_generator.state     # the same draws consumed
    assert ph.shape == (2, lines.lines.k.size)
    np.testing.assert_array_equal(lines.draw_many([np.random.default_rng(5)])[0], ph)
    with pytest.raises(InputError, match="phases"):
        lines.heights(np.zeros((2, 3, 4)))
    with pytest.raises(InputError, match="rng"):
        lines.draw_many([5])
    with pytest.raises(InputError, match="track"):
        TwoTrackLines("C", 200.0, track=0.0)


@pytest.mark.parametrize("rngs", ["own", "shared"])
def test_episode_two_track_roads_are_the_roads_drawn_one_by_one(rngs):
    """draw_episodes batches the iso2 roads (beside iso and event roads, speeds drawn);
    each env's road and Generator state are those of the one-by-one path."""
    config = EnvConfig(roads=("iso2:C", "iso:B", "iso2:D", "bump"), speed=(15.0, 25.0),
                       max_steps=300)
    k = 10
    gens = _rngs(9, k) if rngs == "own" else [np.random.default_rng(9)] * k
    roads, speeds = draw_episodes(config, gens)
    ref_rngs = _rngs(9, k) if rngs == "own" else [np.random.default_rng(9)] * k
    lo, hi = config.speed_range
    seen = set()
    for i, rng in enumerate(ref_rngs):
        spec = config.roads[int(rng.integers(len(config.roads)))]
        speed = float(rng.uniform(lo, hi))
        assert speeds[i] == speed
        length = max(speed * config.episode_time, MIN_ROAD_LENGTH)
        ref = road_from_spec(spec, rng, length=length)
        seen.add(spec)
        assert type(roads[i]) is type(ref) and roads[i].name == ref.name
        for a, b in zip(getattr(roads[i], "tracks", (roads[i],)),
                        getattr(ref, "tracks", (ref,)), strict=True):
            assert a.name == b.name
            np.testing.assert_array_equal(a.distance, b.distance)
            np.testing.assert_array_equal(a.height, b.height)
    assert {"iso2:C", "iso2:D"} <= seen
    if rngs == "own":
        for a, b in zip(gens, ref_rngs, strict=True):
            assert a.bit_generator.state == b.bit_generator.state


def _episode(env, seed, steps, actions, options=None):
    obs, _ = env.reset(seed=seed, options=options)
    out = [obs.ravel()]
    for k in range(steps):
        obs, reward, *_ = env.step(actions[k])
        out.append(np.concatenate([obs.ravel(), reward]))
    return out


@pytest.mark.parametrize("roads", [("iso2:C", "iso2:D"), ("iso:B", "iso:C", "iso:D")])
def test_seeded_full_car_episodes_do_not_depend_on_the_batch(roads):
    """Sub-env i of a vector env reset with seed s runs the episode of a vector env of other
    size reset with seed s + i (here also past a refill of the held road rows, step ~100),
    and on the grid roads as on the same roads given whole (sampled by `sample_roads`)."""
    kw = {"roads": roads, "max_steps": 120, "autoreset_mode": "Disabled", "stroke": None}
    rng = np.random.default_rng(0)
    big = SuspensionVectorEnv(6, "full", **kw)
    actions = rng.uniform(-1, 1, (120, 6, big.single_action_space.shape[0]))
    a = _episode(big, 40, 120, actions)
    small = SuspensionVectorEnv(2, "full", **kw)
    b = _episode(small, [44, 45], 120, actions[:, 4:])
    d = len(a[0]) // 6
    for k, (row_a, row_b) in enumerate(zip(a, b, strict=True)):
        if k == 0:
            np.testing.assert_array_equal(row_a[4 * d:], row_b)
        else:
            np.testing.assert_array_equal(row_a[4 * d:6 * d], row_b[:2 * d])
            np.testing.assert_array_equal(row_a[6 * d + 4:], row_b[2 * d:])
    config = small.config
    drawn, speeds = draw_episodes(config, [np.random.default_rng(np.random.SeedSequence(s))
                                           for s in (44, 45)], small._batch.ahead_steps)
    given = SuspensionVectorEnv(2, "full", **kw)
    c = _episode(given, [44, 45], 120, actions[:, 4:],
                 options={"road": drawn, "speed": list(speeds)})
    for row_b, row_c in zip(b, c, strict=True):
        np.testing.assert_array_equal(row_b, row_c)
    two = roads[0].startswith("iso2")
    assert isinstance(drawn[0], tt.TwoTrackRoad) == two
    assert (small._batch.loop.roads.z.shape[0] == 4) == two     # a row per right track


def test_a_quarter_car_keeps_only_the_left_track():
    env = SuspensionVectorEnv(3, "iso", roads=("iso2:C",), max_steps=50)
    ref = SuspensionVectorEnv(3, "iso", roads=("iso2:C",), max_steps=50)
    drawn, speeds = draw_episodes(ref.config, [np.random.default_rng(np.random.SeedSequence(s))
                                               for s in (3, 4, 5)], ref._batch.ahead_steps)
    np.testing.assert_array_equal(
        env.reset(seed=3)[0], ref.reset(seed=3, options={"road": [r.left for r in drawn],
                                                         "speed": list(speeds)})[0])
    assert env._batch.loop.roads.z.shape[0] == 3
