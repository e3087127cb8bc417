"""Problem size checked up front: an estimate of the memory a job needs against what is free.

A command computes its estimate from its inputs (steps, samples, envs, buffer
rows) before allocating anything and calls `require_memory`; a job that
cannot fit gets an `InputError` naming the size, the estimate and the limit,
instead of an allocation failure (or hours of swapping) later.
"""

from __future__ import annotations

import os

from .validation import InputError

MEMORY_FRACTION = 0.8
"""Share of the memory available at start that one job may plan to use [-]."""
_FALLBACK_BYTES = 4 * 2**30
"""Assumed available memory where the platform does not tell [B]."""
MAX_SEED = 2**63 - 1
"""Largest seed accepted (torch's `manual_seed` and numpy both take it) [-]."""


def available_memory() -> int:
    """Memory available to a new job [B]: MemAvailable on Linux, else physical memory."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - exotic platforms
        return _FALLBACK_BYTES


def memory_limit() -> int:
    """What one job may plan to use [B]: `MEMORY_FRACTION` of `available_memory`."""
    return int(MEMORY_FRACTION * available_memory())


def format_bytes(n: float) -> str:
    """1.5e9 → "1.4 GiB"."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} EiB"                        # pragma: no cover


def require_memory(estimate: float, what: str, limit: int | None = None) -> None:
    """Raise `InputError` if `estimate` [B] exceeds the limit.

    `what` names the inputs that set the size, e.g. ``"--duration = 1e9 (1e11 steps)"``.
    """
    limit = memory_limit() if limit is None else limit
    if estimate > limit:
        raise InputError(f"{what}: needs about {format_bytes(estimate)} of memory, more than "
                         f"the {format_bytes(limit)} this job may use ({MEMORY_FRACTION:.0%} "
                         "of the memory available); make the problem smaller")


def machine_cores() -> int:
    """CPU cores this process may run on [-] (its affinity where the platform tells)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):           # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def require_threads(threads: object, field: str) -> int:
    """Raise `InputError` unless `threads` is an integer in [1, `machine_cores`]; return it.

    A thread count beyond the cores only slows a run down, and torch aborts at start-up
    on a count of many thousands, so a new run is refused one."""
    cores = machine_cores()
    ok = isinstance(threads, int) and not isinstance(threads, bool) and 1 <= threads <= cores
    if not ok:
        raise InputError(f"{field} = {threads!r}: must be an integer in 1..{cores} (this "
                         "machine's cores)")
    return threads


def thread_count(threads: int) -> int:
    """`threads`, at most `machine_cores`: what a resumed run whose config came from a larger
    machine uses."""
    return max(1, min(int(threads), machine_cores()))


def threads_warning(threads: int, field: str) -> str | None:
    """One line saying that a resumed run's saved `threads` are capped at this machine's
    cores (`thread_count`), None when they fit.

    A resumed run keeps its saved config (its checkpoints are checked against it), so it
    is not refused for a count a larger machine gave it: it runs on the cores there are,
    and says so once."""
    used = thread_count(threads)
    if used == threads:
        return None
    return (f"{field} = {threads}: more than this machine's {machine_cores()} cores; the "
            f"resumed run uses {used} threads (the saved config is kept; numbers may differ "
            f"in the last digits from a run on {threads})")


def require_seed(seed: object, field: str) -> int:
    """Raise `InputError` unless `seed` is an integer in [0, 2**63 − 1]; return it."""
    ok = isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed <= MAX_SEED
    if not ok:
        raise InputError(f"{field} = {seed!r}: must be an integer in [0, 2**63 - 1]")
    return seed
