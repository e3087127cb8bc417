"""How many threads a batched kernel gets: batch size, a setting, and timing of both kernels.

numba's threaded kernels (OpenMP layer) split a batch over threads and wait at a barrier
for the slowest. On a machine whose cores other processes also use, one of those threads
waits for a core and the whole call waits for it: on 2 shared cores the threaded
quarter-car kernel ran at 0.5–1.3 M car-steps/s where one thread ran at 4.3 M (issue 13).
So the kernel is chosen per call, from

1. the batch: fewer than ``min_parallel`` cars run the serial kernel (threads cost more
   than they give);
2. ``SUSPENSIONLAB_NUM_THREADS``: an integer >= 1 fixes the count (1 = always the serial
   kernel; a Ray trial sets 1), ``auto`` or unset = by timing; capped at numba's
   ``NUMBA_NUM_THREADS``;
3. timing (`AdaptiveChoice`): each call site (kernel, batch size to a power of 2, work per
   car) times its calls, the serial kernel's and the threaded one's (all of numba's
   threads), and runs the faster. The estimate of each is the mean of its last
   `WINDOW` calls [s]; the kernel in use is kept unless the other one is faster by more
   than `MARGIN` (hysteresis). A site starts on the serial kernel, times it, then
   *probes* the threaded one: up to `WINDOW` calls in a row, one if its first call is not
   faster. Probes recur `PROBE_FIRST` calls after a switch, the interval doubling up to
   `PROBE_MAX` while they confirm the choice and long enough that the probes of a much
   slower kernel take at most `PROBE_COST` of the time; and, on the threaded kernel, at
   once when it becomes slower than the serial one's last estimate: a CPU hog that starts
   beside a threaded run moves it to the serial kernel after `WINDOW` − 1 slow calls (a
   slower serial kernel does not probe the threads early: a load slows them more). The first call of
   each kernel in the process is not counted (numba compiles or loads it then).

Unlike the load average (which an earlier version read), the timing sees a new load at
once and measures what matters: whether the threads make this call faster on this machine
now. A busy machine therefore runs the serial kernel, which is never slower than one thread
of the threaded one (benchmarks/bench_env.py, BENCHMARKS.md). Only two counts are compared,
one thread and all of numba's (on a machine with many cores and a partial load, a count in
between may be faster; not explored).
"""

from __future__ import annotations

import math
import os
import time
from collections import deque
from collections.abc import Callable

import numba

from ..common.validation import InputError

ENV_VAR = "SUSPENSIONLAB_NUM_THREADS"
"""Environment variable: an integer >= 1 fixes the kernel's thread count; ``auto`` (or
unset) picks it by timing."""

WINDOW = 3
"""Calls whose mean is a kernel's time estimate (and the calls of one probe)."""
MARGIN = 0.1
"""Hysteresis: the other kernel replaces the one in use when faster by more than this
fraction."""
PROBE_FIRST = 20
"""Calls between two probes of the other kernel after a switch."""
PROBE_MAX = 1000
"""Longest interval between probes [calls] (the interval doubles while probes confirm)."""
PROBE_COST = 0.02
"""Largest share of the time the probes of a slower kernel may take: the interval after a
probe is at least its call's duration over the kept one's, divided by this."""

clock: Callable[[], float] = time.perf_counter
"""The timer of the calls [s] (a test replaces it)."""


def parse_setting(value: str | None) -> int | None:
    """The thread count a `ENV_VAR` value fixes, or None for ``auto``/unset.

    Raises
    ------
    InputError
        For anything but ``auto``, empty or an integer >= 1.
    """
    if value is None or value.strip().lower() in ("", "auto"):
        return None
    try:
        k = int(value.strip())
    except ValueError:
        k = 0
    if k < 1:
        raise InputError(f"{ENV_VAR} = {value!r}: must be an integer >= 1 or 'auto'")
    return k


def max_threads() -> int:
    """numba's thread pool size (``NUMBA_NUM_THREADS``, by default the core count)."""
    return int(numba.config.NUMBA_NUM_THREADS)


class AdaptiveChoice:
    """The serial or the threaded kernel for one call site, by timing both (module docstring).

    `choose` gives the thread count for the next call (1 = serial), `record` takes that
    call's duration [s] (or any measure proportional to it). Deterministic given the
    durations (no clock of its own).

    Parameters
    ----------
    threads : int
        The threaded kernel's count (>= 2).
    """

    def __init__(self, threads: int) -> None:
        self.arms = (1, int(threads))
        self.times = {k: deque(maxlen=WINDOW) for k in self.arms}
        """The last `WINDOW` durations of each kernel [s]."""
        self.current = 1
        """The kernel in use (its thread count); first the serial one, then the faster."""
        self.probe_left = 0
        """Calls of the other kernel left in the running probe."""
        self.interval = WINDOW
        """Calls of the kernel in use until the next probe (first: time it, then probe)."""
        self.since_probe = 0
        self.counts = {k: 0 for k in self.arms}
        """Calls run on each kernel (for reports)."""

    def estimate(self, k: int) -> float:
        """Mean of kernel k's last durations [s] (inf before any). The mean, not the
        median: beside a CPU hog a threaded call is mostly fast and now and then waits a
        scheduler slice for its shared core, and the throughput is the mean (the median
        of such calls kept a threaded run at 0.70 of one thread, BENCHMARKS.md)."""
        t = self.times[k]
        return sum(t) / len(t) if t else float("inf")

    def _other(self) -> int:
        return self.arms[0] if self.current == self.arms[1] else self.arms[1]

    def choose(self) -> int:
        """Thread count of the next call."""
        return self._other() if self.probe_left else self.current

    def record(self, k: int, seconds: float, warm_up: bool = False) -> None:
        """The call on kernel k took `seconds` [s] (not counted if `warm_up`: the kernel's
        first call in the process): update the estimates and the choice."""
        self.counts[k] += 1
        if warm_up:
            return
        self.times[k].append(seconds)
        if self.probe_left:
            if k == self._other():
                self.probe_left -= 1
                if seconds >= self.estimate(self.current):
                    self.probe_left = 0               # not faster at all: stop here
                if not self.probe_left:
                    self._decide()
            return
        if k != self.current:
            return
        self.since_probe += 1
        # Re-time the other kernel when it is time, or at once when the threaded kernel in
        # use got slower than the serial one's estimate (a new hog). A slower serial kernel
        # is no such sign (a load slows the threads more), and probing then cost 0.83 of
        # one thread beside a hog (BENCHMARKS.md).
        slower = (self.current != 1 and
                  self.estimate(self.current) * (1 - MARGIN) > self.estimate(self._other()))
        if slower or self.since_probe >= self.interval:
            self.times[self._other()].clear()
            self.probe_left = WINDOW
            self.since_probe = 0

    def _decide(self) -> None:
        """After a probe: switch if the other kernel is faster by more than `MARGIN`; else
        probe half as often, and so that probes take at most `PROBE_COST` of the time (up
        to every `PROBE_MAX` calls)."""
        other = self._other()
        mine, theirs = self.estimate(self.current), self.estimate(other)
        if theirs < (1 - MARGIN) * mine:
            self.current = other
            self.interval = PROBE_FIRST
        else:
            cost = theirs / mine if mine > 0 else 1.0     # a probe call in calls in use
            self.interval = min(max(2 * self.interval, PROBE_FIRST,
                                    math.ceil(cost / PROBE_COST)), PROBE_MAX)


_sites: dict[tuple, AdaptiveChoice] = {}


def _site(parallel: Callable, n: int, work: int, threads: int) -> AdaptiveChoice:
    """The `AdaptiveChoice` of a kernel at a batch size and work per car (each to a power of
    2), on `threads` threads."""
    key = (parallel, int(n).bit_length(), int(work).bit_length(), threads)
    site = _sites.get(key)
    if site is None:
        site = _sites[key] = AdaptiveChoice(threads)
    return site


_warm: set = set()
"""Kernels called once in this process (their first call compiles or loads them)."""


def reset_choices() -> None:
    """Forget every site's timings (the next calls time both kernels afresh)."""
    _sites.clear()


def choice_counts() -> dict[int, int]:
    """Calls run by the timing policy so far, per thread count, summed over sites."""
    out: dict[int, int] = {}
    for site in _sites.values():
        for k, c in site.counts.items():
            out[k] = out.get(k, 0) + c
    return out


def _timed(kernel: Callable, site: AdaptiveChoice, k: int, units: int) -> Callable:
    """`kernel`, its duration per unit of work (car × work) reported to `site` as a call on
    k threads."""
    def run(*args):
        first = kernel not in _warm
        t0 = clock()
        result = kernel(*args)
        site.record(k, (clock() - t0) / units, warm_up=first)
        _warm.add(kernel)
        return result
    return run


def pick_kernel(n: int, serial: Callable, parallel: Callable, min_parallel: int,
                work: int = 1) -> Callable:
    """The kernel to run a batch of `n` with: `serial`, or `parallel` with its thread count
    set (`numba.set_num_threads`, per calling thread); by `ENV_VAR` or, unset, by timing
    (the `AdaptiveChoice` of the site: `parallel`, `n` and `work` to a power of 2; the
    durations are per car and unit of `work`, e.g. the sub-steps per car). Call the
    returned kernel once."""
    if n < min_parallel:
        return serial
    cap = max_threads()
    fixed = parse_setting(os.environ.get(ENV_VAR))
    if fixed is not None or cap == 1:
        threads = 1 if fixed is None else min(fixed, cap)
        if threads == 1:
            return serial
        numba.set_num_threads(threads)
        return parallel
    site = _site(parallel, n, work, cap)
    threads = site.choose()
    units = max(1, int(n) * int(work))
    if threads == 1:
        return _timed(serial, site, 1, units)
    numba.set_num_threads(threads)
    return _timed(parallel, site, threads, units)
