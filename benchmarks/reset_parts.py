"""The pieces of a reset of 4096 ISO envs, the construction before (0c5505f) against now.

    SUSPENSIONLAB_NUM_THREADS=1 .venv/bin/python benchmarks/reset_parts.py

In one process, alternated, 7 rounds, median CPU time (one thread) of the 4096 roads as
the ISO env's 3 groups of 1365 roads of 200 m: the Generators of ``reset(seed=...)``
(gymnasium's ``np_random`` against `envs.vector_env._np_random`), the phase draws (one
``uniform`` per road and a stack against `IsoLines.draw_many`) and the heights (numpy
phasors, spectrum, inverse FFT against `IsoLines.heights`). The old pieces are kept here
as they were; both sides give the same numbers, which the script asserts.
"""

from __future__ import annotations

import os
import time

import numpy as np
from gymnasium.utils import seeding

from suspensionlab.envs.vector_env import _np_random
from suspensionlab.roads import iso8608
from suspensionlab.roads.presets import iso_lines

LINES = iso_lines("C", 200.0)
K = 1365


def old_generators() -> list:
    return [seeding.np_random(100 + i)[0] for i in range(K)]


def new_generators() -> list:
    return [_np_random(100 + i) for i in range(K)]


def old_draws(rngs) -> np.ndarray:
    return np.stack([LINES.draw_phases(r) for r in rngs])


def old_heights(ph: np.ndarray) -> np.ndarray:
    """The construction before: float64 phasors by numpy, the spectrum by slices, the FFT."""
    out = np.empty((ph.shape[0], LINES.n_int + 1))
    n_int, k, a = LINES.n_int, LINES.k, LINES.amplitude
    scale = 0.5 * n_int * a
    for s in range(0, ph.shape[0], 256):
        p = ph[s:s + 256]
        c, sn = iso8608._unit_phasors(p)
        spectrum = np.zeros((p.shape[0], n_int // 2 + 1), dtype=np.complex128)
        spectrum.real[:, k[0]:k[-1] + 1] = scale * c
        spectrum.imag[:, k[0]:k[-1] + 1] = scale * sn
        spectrum[:, -1] = n_int * a[-1] * c[:, -1]
        rows = out[s:s + p.shape[0]]
        np.fft.irfft(spectrum, n=n_int, axis=1, out=rows[:, :n_int])
        rows[:, n_int] = rows[:, 0]
    return out


def main() -> None:
    res: dict[str, list[float]] = {}

    def timed(key, fn, *args):
        c0 = time.process_time()
        out = fn(*args)
        res.setdefault(key, []).append(time.process_time() - c0)
        return out

    rngs = new_generators()
    ph = LINES.draw_many(rngs)
    LINES.heights(ph)                                   # compile / cache load
    for _ in range(7):
        timed("Generators, before", old_generators)
        rngs = timed("Generators, after", new_generators)
        a = timed("phase draws, before", old_draws, old_generators())
        b = timed("phase draws, after", LINES.draw_many, rngs)
        assert np.array_equal(a, b)
        x = timed("heights, before", old_heights, b)
        y = timed("heights, after", LINES.heights, b)
        assert np.array_equal(x, y)
    for key, v in res.items():
        print(f"{key:<22} {3 * np.median(v):.3f} CPU-s for {3 * K} roads")
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
