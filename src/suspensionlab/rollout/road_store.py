"""Each car's road, kept as drawn and sampled at the integrator's grid on demand.

`Rollout` holds only a window of road rows per car (``road_chunk``); this store keeps
what the rows are made from, per car one of:

- a **grid road**: a profile on the store's spatial grid x_i = i·dx (every ``iso:*`` and
  ``paper:*`` road the envs draw is one), kept time-major (grid row, car) with the car's
  speed; rows are interpolated when asked for, exactly as `RoadProfile.sample` does
  (``np.interp`` of x0 + (v·dt_sub)·k: the same bracket, the same arithmetic, so the same
  heights to the last bit). A road shorter than the grid is padded with its last height,
  which is what ``np.interp`` returns past the end anyway;
- a **sampled road**: heights already at the sub-step grid, (C, rows) per car (any other
  road: `sample_roads`).

So a 200 m ISO road at dx = 0.05 m costs 4001 floats per car instead of its 10 002
integrator samples (20 m/s, 1 kHz), and no per-road Python object or interpolation call.
"""

from __future__ import annotations

import numba
import numpy as np

from ..vehicle.threads import pick_kernel

BLOCK = 32
"""Cars interpolated together (one output row segment per sub-step row)."""
PARALLEL_MIN_CARS = 512
"""Cars from which the rows are interpolated on numba's threads (`vehicle.threads`)."""


def _make_interp(parallel: bool):
    """`_interp_rows`, serial or with the blocks of cars spread over numba's threads."""
    rng = numba.prange if parallel else range

    @numba.njit(parallel=parallel, cache=True)
    def interp_rows(z, xp, cars, start, step, r0, out):   # pragma: no cover - compiled
        """out[r, i] = np.interp(start + step[i]·(r0[i] + r), xp, z[cars[i]]), bit for bit.

        Per car the bracket xp[lo] <= x < xp[lo + 1] is found once by bisection and then
        advanced (x grows with r); cars go in blocks so that the reads of each car's row and
        the writes of each output row stay sequential.
        """
        n_x = xp.size
        count = out.shape[0]
        for blk in rng((cars.size + BLOCK - 1) // BLOCK):
            b0 = blk * BLOCK
            b1 = min(b0 + BLOCK, cars.size)
            lo = np.zeros(BLOCK, dtype=np.int64)
            for i in range(b0, b1):
                xv = start + step[i] * np.float64(r0[i])
                a, b = 0, n_x - 1
                while b - a > 1:
                    mid = (a + b) >> 1
                    if xp[mid] <= xv:
                        a = mid
                    else:
                        b = mid
                lo[i - b0] = a
            for r in range(count):
                for i in range(b0, b1):
                    car = cars[i]
                    xv = start + step[i] * np.float64(r0[i] + r)
                    if xv < xp[0]:
                        out[r, i] = z[car, 0]
                        continue
                    if xv >= xp[n_x - 1]:
                        out[r, i] = z[car, n_x - 1]
                        continue
                    j = lo[i - b0]
                    while xp[j + 1] <= xv:
                        j += 1
                    lo[i - b0] = j
                    if xv == xp[j]:
                        out[r, i] = z[car, j]
                    else:
                        slope = (z[car, j + 1] - z[car, j]) / (xp[j + 1] - xp[j])
                        out[r, i] = slope * (xv - xp[j]) + z[car, j]

    return interp_rows


_interp_serial = _make_interp(False)
_interp_parallel = _make_interp(True)


def _interp_rows(z, xp, cars, start, step, r0, out) -> None:
    """Interpolated road rows (see `_make_interp`), threaded by the `vehicle.threads` policy
    for many cars (the rows of a reset or a refill of 4096 ISO envs)."""
    kernel = pick_kernel(cars.size, _interp_serial, _interp_parallel, PARALLEL_MIN_CARS,
                         work=out.shape[0])
    kernel(z, xp, cars, start, step, r0, out)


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
    """

    def __init__(self, n: int, offsets, dt_sub: float) -> None:
        self.n = int(n)
        self.offsets = tuple(float(o) for o in offsets)
        self.dt_sub = float(dt_sub)
        self.dx: float | None = None
        """The grid step of the grid roads [m] (set by the first)."""
        self.z = np.zeros((self.n, 0))
        """Grid roads' heights (car, grid row) [m]."""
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
        """Cars `idx` get grid roads: heights `z` (len(idx), rows) at x_i = i·dx [m], driven at
        `speeds` [m/s]."""
        if not self.fits(dx):
            raise ValueError(f"grid roads of step {dx} m: the store's step is {self.dx} m")
        idx = np.asarray(idx, dtype=np.intp)
        rows = z.shape[1]
        if self.dx is None:
            self.dx = float(dx)
        old = self.z.shape[1]
        if rows > old:                                 # a longer road: grow, pad the others
            grown = np.empty((self.n, rows))
            grown[:, :old] = self.z
            grown[:, old:] = self.z[:, old - 1:old] if old else 0.0
            self.z = grown
            self.xp = self.dx * np.arange(rows)
        self.z[idx, :rows] = z
        self.z[idx, rows:] = z[:, -1:]
        self.speed[idx] = speeds
        self.is_grid[idx] = True
        for i in idx.tolist():
            self.sampled.pop(i, None)

    def forget(self) -> None:
        """Drop every road (a rollout that holds all rows of every car needs none)."""
        self.z = np.zeros((self.n, 0))
        self.xp = np.zeros(0)
        self.is_grid[:] = False
        self.sampled.clear()

    def set_sampled(self, idx: np.ndarray, heights: np.ndarray) -> None:
        """Cars `idx` get roads already sampled at the sub-step grid, (len(idx), C, rows) [m]."""
        for k, i in enumerate(np.asarray(idx, dtype=np.intp).tolist()):
            self.sampled[i] = heights[k]
            self.is_grid[i] = False

    def rows(self, idx: np.ndarray, r0: np.ndarray, count: int) -> np.ndarray:
        """Road rows r0[i] … r0[i] + count − 1 of cars `idx`, shape (count, len(idx), C) [m]
        (rows past a sampled road's end repeat its last one)."""
        idx = np.asarray(idx, dtype=np.intp)
        r0 = np.broadcast_to(np.asarray(r0, dtype=np.int64), idx.shape)
        out = np.empty((count, idx.size, len(self.offsets)))
        grid = self.is_grid[idx]
        if grid.any():
            g = np.flatnonzero(grid)
            cars = idx[g]
            step = self.speed[cars] * self.dt_sub               # v·dt_sub first, as sample()
            direct = len(self.offsets) == 1 and g.size == idx.size    # write into out
            col = out[:, :, 0] if direct else np.empty((count, g.size))
            for c, off in enumerate(self.offsets):
                _interp_rows(self.z, self.xp, cars, self.xp[0] - off, step, r0[g], col)
                if not direct:
                    out[:, g, c] = col
        for j in np.flatnonzero(~grid).tolist():
            h = self.sampled[int(idx[j])]
            sel = np.minimum(r0[j] + np.arange(count), h.shape[1] - 1)
            out[:, j, :] = h[:, sel].T
        return out
