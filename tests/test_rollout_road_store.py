"""The rollout's held road rows (`road_chunk`) and `RoadStore`: the same heights as sampling
each road whole (`sample_roads`, i.e. np.interp of the profile), to the bit."""

import numpy as np
import pytest

import suspensionlab.envs.core as core
from suspensionlab.envs import SuspensionVectorEnv
from suspensionlab.roads.profile import RoadProfile
from suspensionlab.rollout.road_store import RoadStore


class _Corners:
    def __init__(self, offsets):
        self.corner_offsets, self.corner_tracks = offsets, (0,) * len(offsets)


def test_store_rows_are_np_interp_of_the_profiles_to_the_bit():
    rng = np.random.default_rng(4)
    dx, dt_sub, offsets = 0.05, 0.001, (0.0, 1.3)
    lengths = [81, 120, 101]                           # grid rows: shorter roads are padded
    speeds = np.array([20.0, 13.7, 25.1])
    store = RoadStore(4, offsets, dt_sub)
    z = [rng.normal(size=k) for k in lengths]
    store.set_grid(np.array([0, 2]), np.stack([z[0], z[2][:81]]), dx, speeds[[0, 2]])
    store.set_grid(np.array([1]), z[1][None], dx, speeds[[1]])    # grows the grid
    store.set_grid(np.array([2]), z[2][None], dx, speeds[[2]])
    sampled = rng.normal(size=(1, 2, 50))
    store.set_sampled(np.array([3]), sampled)
    r0 = np.array([0, 37, 170, 45])
    got = store.rows(np.arange(4), r0, 60)
    for car in range(3):
        road = RoadProfile(dx * np.arange(lengths[car]), z[car])
        for c, off in enumerate(offsets):
            full = road.sample(speeds[car], dt_sub, 300, None if off == 0 else -off)
            np.testing.assert_array_equal(got[:, car, c], full[r0[car]:r0[car] + 60])
    np.testing.assert_array_equal(got[:5, 3], sampled[0][:, 45:50].T)
    np.testing.assert_array_equal(got[5:, 3], np.repeat(sampled[0][:, -1:].T, 55, axis=0))
    with pytest.raises(ValueError, match="step"):
        store.set_grid(np.array([0]), z[0][None], 0.02, speeds[:1])


def _run(env, steps, actions):
    out = []
    for k in range(steps):
        obs, reward, *_ = env.step(actions[k])
        out.append(np.concatenate([obs.ravel(), reward]))
    return np.array(out)


@pytest.mark.parametrize("config", ["iso", "half"])
def test_held_rows_step_like_the_whole_grid(monkeypatch, config):
    """An ISO episode of 300 steps (3002 road rows) on 1024 held rows: the cars refill at
    steps ~100 and ~200, some after a partial reset at different times; every observation
    and reward equals the whole-grid rollout's."""
    n, rng = 5, np.random.default_rng(0)
    kw = {"max_steps": 300, "autoreset_mode": "Disabled", "stroke": None}
    chunked = SuspensionVectorEnv(n, config, **kw)
    monkeypatch.setattr(core, "ROAD_CHUNK", None)
    whole = SuspensionVectorEnv(n, config, **kw)
    assert chunked._batch.loop.road_held == 1024 and whole._batch.loop.road_held == 3002
    a = rng.uniform(-1, 1, (300, n, chunked.single_action_space.shape[0]))
    o1, _ = chunked.reset(seed=3)
    o2, _ = whole.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(_run(chunked, 150, a), _run(whole, 150, a))
    mask = np.array([False, True, False, True, False])
    o1, _ = chunked.reset(seed=9, options={"reset_mask": mask})
    o2, _ = whole.reset(seed=9, options={"reset_mask": mask})
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(_run(chunked, 140, a[150:]), _run(whole, 140, a[150:]))
    assert chunked._batch.loop.road.nbytes < whole._batch.loop.road.nbytes / 2


def test_threaded_rows_equal_the_serial_rows_to_the_bit():
    """600 cars (the threaded kernel's size) in blocks of BLOCK, against np.interp too: three
    (offset, track) groups under four corners, half the cars on two tracks (the others'
    right track is their left row: copied), written into scattered output columns."""
    from suspensionlab.rollout import road_store as rs

    rng = np.random.default_rng(9)
    n, rows, count = 600, 90, 40
    z = rng.normal(size=(2 * n, rows))
    xp = 0.05 * np.arange(rows)
    cars = rng.permutation(n)[:555]
    two = rng.random(cars.size) < 0.5
    right = np.where(two, cars + n, cars)
    zrow = np.stack([cars, right, cars], axis=1).astype(np.int64)
    starts = np.array([-0.7, -0.7, -2.1])
    same = np.array([-1, 0, -1])
    group = np.array([0, 1, 2, 1])
    step = rng.uniform(0.01, 0.03, cars.size)
    r0 = rng.integers(0, 50, cars.size)
    cols = rng.permutation(cars.size + 7)[:cars.size]
    outs = []
    for kernel in (rs._interp_serial, rs._interp_parallel):
        out = np.full((count, cars.size + 7, 4), np.nan)
        kernel(z, xp, zrow, starts, same, step, r0, cols, group, out)
        outs.append(out)
    np.testing.assert_array_equal(outs[0], outs[1])
    for i in (0, 1, 2, 300, cars.size - 1):
        k = r0[i] + np.arange(count)
        for c, g in enumerate(group):
            x = starts[g] + step[i] * k
            np.testing.assert_array_equal(outs[0][:, cols[i], c], np.interp(x, xp, z[zrow[i, g]]))


@pytest.mark.parametrize("corners", [4, 1])
@pytest.mark.parametrize("r0", [0, 290])
def test_shared_bracket_rows_equal_the_per_car_rows_to_the_bit(r0, corners):
    """Cars at one speed from one row (the envs' refills): the shared-bracket kernel gives
    the per-car kernel's bits, serial and threaded, before the road's start (a rear axle),
    on grid points, and past the road's end (r0 = 290: 90 rows of 0.05 m end at 4.45 m)."""
    from suspensionlab.rollout import road_store as rs

    rng = np.random.default_rng(11)
    n, rows, count = 600, 90, 40
    z = rng.normal(size=(2 * n, rows))
    xp = 0.05 * np.arange(rows)
    cars = np.arange(0, n, 2)
    right = np.where(rng.random(cars.size) < 0.3, cars + n, cars)
    zrow = np.stack([cars, right, cars, right], axis=1).astype(np.int64)
    starts = np.array([0.0, 0.0, -1.37, -1.37])
    same = np.array([-1, 0, -1, 2])
    group = np.array([0, 1, 2, 3])
    if corners == 1:                                  # a quarter car (its own kernel path)
        zrow, starts, same, group = zrow[:, 2:3].copy(), starts[2:3], same[:1], group[:1]
    step = np.full(cars.size, 0.02)                   # every 5th row lands on a grid point
    first = np.full(cars.size, r0, dtype=np.int64)
    cols = np.arange(cars.size)
    ref = np.empty((count, cars.size, corners))
    rs._interp_serial(z, xp, zrow, starts, same, step, first, cols, group, ref)
    for kernel in (rs._shared_serial, rs._shared_parallel):
        out = np.full_like(ref, np.nan)
        kernel(z, xp, zrow, starts, same, 0.02, r0, cols, group, out)
        np.testing.assert_array_equal(out, ref)
    for c in {0, corners - 1}:
        x = starts[c] + 0.02 * (r0 + np.arange(count))
        np.testing.assert_array_equal(ref[:, 5, c], np.interp(x, xp, z[zrow[5, c]]))
    x = starts + 0.02 * r0
    assert x[-1] < 0 < xp[-1] - x[-1] if r0 == 0 else x[-1] < xp[-1] < x[-1] + 0.02 * count
