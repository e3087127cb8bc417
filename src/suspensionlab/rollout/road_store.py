"""Each car's road, kept as drawn and sampled at the integrator's grid on demand.

`Rollout` holds only a window of road rows per car (``road_chunk``); this store keeps
what the rows are made from, per car one of:

- a **grid road**: a profile on the store's spatial grid x_i = i·dx (every ``iso:*``,
  ``iso2:*`` and ``paper:*`` road the envs draw is one), one row of heights per car and
  track (a second row for the right track of a two-track road), with the car's speed;
  rows are interpolated when asked for, exactly as `RoadProfile.sample` does (``np.interp``
  of x0 + (v·dt_sub)·k: the same bracket, the same arithmetic, so the same heights to the
  last bit). A road shorter than the grid is padded with its last height, which is what
  ``np.interp`` returns past the end anyway;
- a **sampled road**: heights already at the sub-step grid, (C, rows) per car (any other
  road: `sample_roads`).

So a 200 m ISO road at dx = 0.05 m costs 4001 floats per car and track instead of its
10 002 integrator samples per corner (20 m/s, 1 kHz), and no per-road Python object or
interpolation call. Corners at the same offset on the same road row (a full car's left and
right wheels on a single-track road) are interpolated once. When every car asked for drives
at the same speed from the same row (the envs' refills and full resets at a fixed speed),
the bracket and the fraction of each row are shared by all cars and found once per row.
"""

from __future__ import annotations

import numba
import numpy as np

from ..vehicle.threads import pick_kernel

BLOCK = 32
"""Cars interpolated together (one output row segment per sub-step row)."""
SHARED_BLOCK = 128
"""`BLOCK` of the shared-bracket kernel (no per-car state: longer runs per row)."""
PARALLEL_MIN_CARS = 512
"""Cars from which the rows are interpolated on numba's threads (`vehicle.threads`)."""


def _make_interp(parallel: bool):
    """`_interp_rows`, serial or with the blocks of cars spread over numba's threads."""
    rng = numba.prange if parallel else range

    @numba.njit(parallel=parallel, cache=True)
    def interp_rows(z, xp, zrow, starts, same, step, r0, cols, group, out
                    ):   # pragma: no cover - compiled
        """out[r, cols[i], c] = np.interp(starts[g] + step[i]·(r0[i] + r), xp, z[zrow[i, g]])
        with g = group[c], bit for bit.

        A group is a (corner offset, track) pair; ``same[g]`` is an earlier group with the
        same offset (or −1): where a car's rows of both are the same row of z (a
        single-track road under both tracks) its heights are copied, not interpolated
        again (the same arithmetic on the same numbers). Per car and group the bracket
        xp[lo] <= x < xp[lo + 1] is found once by bisection and then advanced (x grows
        with r); cars go in blocks so that the reads of each car's row and the writes of
        each output row stay sequential.
        """
        n_x = xp.size
        count = out.shape[0]
        n_groups = starts.size
        n_corners = group.size
        for blk in rng((r0.size + BLOCK - 1) // BLOCK):
            b0 = blk * BLOCK
            nb = min(b0 + BLOCK, r0.size) - b0
            lo = np.zeros((n_groups, BLOCK), dtype=np.int64)
            copy = np.zeros((n_groups, BLOCK), dtype=np.bool_)
            val = np.empty((n_groups, BLOCK))
            for g in range(n_groups):
                s = same[g]
                for k in range(nb):
                    i = b0 + k
                    copy[g, k] = s >= 0 and zrow[i, s] == zrow[i, g]
                    xv = starts[g] + step[i] * np.float64(r0[i])
                    a, b = 0, n_x - 1
                    while b - a > 1:
                        mid = (a + b) >> 1
                        if xp[mid] <= xv:
                            a = mid
                        else:
                            b = mid
                    lo[g, k] = a
            for r in range(count):
                for g in range(n_groups):
                    start = starts[g]
                    s = same[g]
                    for k in range(nb):
                        i = b0 + k
                        if copy[g, k]:
                            val[g, k] = val[s, k]
                            continue
                        car = zrow[i, g]
                        xv = start + step[i] * np.float64(r0[i] + r)
                        if xv < xp[0]:
                            val[g, k] = z[car, 0]
                            continue
                        if xv >= xp[n_x - 1]:
                            val[g, k] = z[car, n_x - 1]
                            continue
                        j = lo[g, k]
                        while xp[j + 1] <= xv:
                            j += 1
                        lo[g, k] = j
                        if xv == xp[j]:
                            val[g, k] = z[car, j]
                        else:
                            slope = (z[car, j + 1] - z[car, j]) / (xp[j + 1] - xp[j])
                            val[g, k] = slope * (xv - xp[j]) + z[car, j]
                for k in range(nb):
                    col = cols[b0 + k]
                    for c in range(n_corners):
                        out[r, col, c] = val[group[c], k]

    @numba.njit(parallel=parallel, cache=True)
    def shared_rows(z, xp, zrow, starts, same, step, r0, cols, group, out
                    ):   # pragma: no cover - compiled
        """`interp_rows` for cars that all have the same step and first row (scalars here):
        each row's bracket j, width xp[j + 1] − xp[j] and fraction x − xp[j] are found once
        for all cars (or the height to copy: z[j] where x is xp[j], the first or the last
        height outside the grid), then per car only (z[j + 1] − z[j]) / width · fraction +
        z[j], the same operations as `interp_rows`, so the same bits."""
        n_x = xp.size
        count = out.shape[0]
        n_groups = starts.size
        n_corners = group.size
        n_cars = zrow.shape[0]
        js = np.empty((n_groups, count), dtype=np.int64)
        width = np.empty((n_groups, count))
        frac = np.empty((n_groups, count))
        copy_z = np.empty((n_groups, count), dtype=np.bool_)
        for g in range(n_groups):
            j = 0
            for r in range(count):
                xv = starts[g] + step * np.float64(r0 + r)
                if xv < xp[0]:
                    js[g, r], copy_z[g, r] = 0, True
                    continue
                if xv >= xp[n_x - 1]:
                    js[g, r], copy_z[g, r] = n_x - 1, True
                    continue
                while xp[j + 1] <= xv:
                    j += 1
                js[g, r] = j
                copy_z[g, r] = xv == xp[j]
                width[g, r] = xp[j + 1] - xp[j]
                frac[g, r] = xv - xp[j]
        if n_corners == 1:                       # one corner (a quarter car): no buffer
            for blk in rng((n_cars + SHARED_BLOCK - 1) // SHARED_BLOCK):
                b0 = blk * SHARED_BLOCK
                nb = min(b0 + SHARED_BLOCK, n_cars) - b0
                for r in range(count):
                    j = js[0, r]
                    if copy_z[0, r]:
                        for k in range(nb):
                            out[r, cols[b0 + k], 0] = z[zrow[b0 + k, 0], j]
                        continue
                    w = width[0, r]
                    f = frac[0, r]
                    for k in range(nb):
                        car = zrow[b0 + k, 0]
                        z0 = z[car, j]
                        out[r, cols[b0 + k], 0] = (z[car, j + 1] - z0) / w * f + z0
            return
        for blk in rng((n_cars + SHARED_BLOCK - 1) // SHARED_BLOCK):
            b0 = blk * SHARED_BLOCK
            nb = min(b0 + SHARED_BLOCK, n_cars) - b0
            val = np.empty((n_groups, SHARED_BLOCK))
            copy = np.zeros((n_groups, SHARED_BLOCK), dtype=np.bool_)
            whole = np.zeros(n_groups, dtype=np.bool_)     # every car of the block copies
            for g in range(n_groups):
                s = same[g]
                n_copy = 0
                for k in range(nb):
                    copy[g, k] = s >= 0 and zrow[b0 + k, s] == zrow[b0 + k, g]
                    n_copy += copy[g, k]
                whole[g] = n_copy == nb
            for r in range(count):
                for g in range(n_groups):
                    s = same[g]
                    if whole[g]:
                        for k in range(nb):
                            val[g, k] = val[s, k]
                        continue
                    j = js[g, r]
                    if copy_z[g, r]:
                        for k in range(nb):
                            val[g, k] = z[zrow[b0 + k, g], j]
                    else:
                        w = width[g, r]
                        f = frac[g, r]
                        for k in range(nb):
                            car = zrow[b0 + k, g]
                            z0 = z[car, j]
                            val[g, k] = (z[car, j + 1] - z0) / w * f + z0
                    for k in range(nb):
                        if copy[g, k]:
                            val[g, k] = val[s, k]
                for k in range(nb):
                    col = cols[b0 + k]
                    for c in range(n_corners):
                        out[r, col, c] = val[group[c], k]

    return interp_rows, shared_rows


_interp_serial, _shared_serial = _make_interp(False)
_interp_parallel, _shared_parallel = _make_interp(True)


def _interp_rows(z, xp, zrow, starts, same, step, r0, cols, group, out) -> None:
    """Interpolated road rows (see `_make_interp`), threaded by the `vehicle.threads` policy
    for many cars (the rows of a reset or a refill of 4096 ISO envs); one shared bracket
    per row when every car has the same step and first row."""
    if step.size and np.all(step == step[0]) and np.all(r0 == r0[0]):
        kernel = pick_kernel(r0.size, _shared_serial, _shared_parallel, PARALLEL_MIN_CARS,
                             work=out.shape[0] * starts.size)
        kernel(z, xp, zrow, starts, same, float(step[0]), int(r0[0]), cols, group, out)
        return
    kernel = pick_kernel(r0.size, _interp_serial, _interp_parallel, PARALLEL_MIN_CARS,
                         work=out.shape[0] * starts.size)
    kernel(z, xp, zrow, starts, same, step, r0, cols, group, out)


class RoadStore:
    """The roads of n cars of one model, rows made on demand (see the module docstring).

    Parameters
    ----------
    n : int
        Cars.
    offsets : sequence of float, [m]
        Each corner's distance behind the first axle (`VehicleModel.corner_offsets`).
    dt_sub : float, [s]
        The integrator's road step.
    tracks : sequence of int, optional
        Each corner's road track, 0 left, 1 right (`VehicleModel.corner_tracks`); all 0 if
        None. A single-track road serves every track.
    """

    def __init__(self, n: int, offsets, dt_sub: float, tracks=None) -> None:
        self.n = int(n)
        self.offsets = tuple(float(o) for o in offsets)
        self.dt_sub = float(dt_sub)
        self.tracks = (0,) * len(self.offsets) if tracks is None else tuple(int(t) for t in tracks)
        if len(self.tracks) != len(self.offsets) or not set(self.tracks) <= {0, 1}:
            raise ValueError(f"tracks = {tracks!r}: must be 0 or 1 per corner "
                             f"({len(self.offsets)} corners)")
        pairs = list(dict.fromkeys(zip(self.offsets, self.tracks, strict=True)))
        self._group = np.array([pairs.index(p) for p in zip(self.offsets, self.tracks,
                                                           strict=True)], dtype=np.int64)
        self._starts_off = np.array([off for off, _ in pairs])
        self._track_of_group = np.array([tr for _, tr in pairs], dtype=np.intp)
        self._same = np.array([next((h for h in range(g) if pairs[h][0] == off), -1)
                               for g, (off, _) in enumerate(pairs)], dtype=np.int64)
        self.dx: float | None = None
        """The grid step of the grid roads [m] (set by the first)."""
        self.z = np.zeros((self.n, 0))
        """Grid roads' heights (row of z, grid row) [m]: car i's track t is row
        ``track_row[i, t]`` (row i, and for a two-track road row n + i for the right track)."""
        self.track_row = np.repeat(np.arange(self.n, dtype=np.int64)[:, None], 2, axis=1)
        """Row of `z` of each car's left and right track (the same row for one track)."""
        self.xp = np.zeros(0)
        """Distances of the grid rows, i·dx [m]."""
        self.speed = np.zeros(self.n)
        self.is_grid = np.zeros(self.n, dtype=bool)
        self.sampled: dict[int, np.ndarray] = {}
        """Sampled roads: car -> heights (C, rows) [m]."""

    def fits(self, dx: float) -> bool:
        """Whether grid roads of step `dx` can join the store."""
        return self.dx is None or dx == self.dx

    def set_grid(self, idx: np.ndarray, z: np.ndarray, dx: float, speeds: np.ndarray) -> None:
        """Cars `idx` get grid roads: heights `z` at x_i = i·dx [m], (len(idx), rows) for one
        track under both or (len(idx), 2, rows) for a left and a right track, driven at
        `speeds` [m/s]. A model whose corners all read the left track keeps only that one."""
        if not self.fits(dx):
            raise ValueError(f"grid roads of step {dx} m: the store's step is {self.dx} m")
        idx = np.asarray(idx, dtype=np.intp)
        two = z.ndim == 3
        if two and z.shape[1] != 2:
            raise ValueError(f"grid roads of shape {z.shape}: two tracks are (K, 2, rows)")
        if two and 1 not in self.tracks:
            z, two = z[:, 0], False
        rows = z.shape[-1]
        if self.dx is None:
            self.dx = float(dx)
        old = self.z.shape[1]
        need = 2 * self.n if two else self.z.shape[0]
        if rows > old or need > self.z.shape[0]:       # grow: pad the others' last height
            grown = np.empty((max(need, self.z.shape[0]), max(rows, old)))
            grown[:self.z.shape[0], :old] = self.z
            grown[:self.z.shape[0], old:] = self.z[:, old - 1:old] if old else 0.0
            grown[self.z.shape[0]:] = 0.0
            self.z = grown
            self.xp = self.dx * np.arange(self.z.shape[1])
        left = z[:, 0] if two else z
        self.z[idx, :rows] = left
        self.z[idx, rows:] = left[:, -1:]
        self.track_row[idx, 1] = idx + self.n if two else idx
        if two:
            self.z[idx + self.n, :rows] = z[:, 1]
            self.z[idx + self.n, rows:] = z[:, 1, -1:]
        self.speed[idx] = speeds
        self.is_grid[idx] = True
        for i in idx.tolist():
            self.sampled.pop(i, None)

    def forget(self) -> None:
        """Drop every road (a rollout that holds all rows of every car needs none)."""
        self.z = np.zeros((self.n, 0))
        self.xp = np.zeros(0)
        self.track_row[:, 1] = np.arange(self.n)
        self.is_grid[:] = False
        self.sampled.clear()

    def set_sampled(self, idx: np.ndarray, heights: np.ndarray) -> None:
        """Cars `idx` get roads already sampled at the sub-step grid, (len(idx), C, rows) [m]."""
        for k, i in enumerate(np.asarray(idx, dtype=np.intp).tolist()):
            self.sampled[i] = heights[k]
            self.is_grid[i] = False

    def rows(self, idx: np.ndarray, r0: np.ndarray, count: int, out: np.ndarray | None = None,
             cols: np.ndarray | None = None) -> np.ndarray:
        """Road rows r0[i] … r0[i] + count − 1 of cars `idx`, shape (count, len(idx), C) [m]
        (rows past a sampled road's end repeat its last one); with `out` (count, K, C) they
        are written into its columns `cols` (default 0 … len(idx) − 1), and `out` returned."""
        idx = np.asarray(idx, dtype=np.intp)
        r0 = np.broadcast_to(np.asarray(r0, dtype=np.int64), idx.shape)
        if out is None:
            out = np.empty((count, idx.size, len(self.offsets)))
        cols = np.arange(idx.size) if cols is None else np.asarray(cols, dtype=np.intp)
        if out.shape[0] != count or out.shape[2] != len(self.offsets) or cols.shape != idx.shape:
            raise ValueError(f"out of shape {out.shape}, {cols.size} columns: need "
                             f"({count}, >= {idx.size}, {len(self.offsets)})")
        grid = self.is_grid[idx]
        if grid.any():
            g = slice(None) if grid.all() else np.flatnonzero(grid)
            cars = idx[g]
            step = self.speed[cars] * self.dt_sub               # v·dt_sub first, as sample()
            zrow = self.track_row[cars][:, self._track_of_group]
            starts = self.xp[0] - self._starts_off
            _interp_rows(self.z, self.xp, np.ascontiguousarray(zrow), starts, self._same, step,
                         np.ascontiguousarray(r0[g]), np.ascontiguousarray(cols[g]),
                         self._group, out)
        for j in np.flatnonzero(~grid).tolist():
            h = self.sampled[int(idx[j])]
            sel = np.minimum(r0[j] + np.arange(count), h.shape[1] - 1)
            out[:, cols[j], :] = h[:, sel].T
        return out
