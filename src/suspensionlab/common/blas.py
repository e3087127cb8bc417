"""One BLAS thread for the package's small matrix products.

numpy's OpenBLAS starts one thread per core and splits even a (1, 500) × (500, 1001)
product between them. On a machine whose cores other processes also use, those threads
spin waiting for each other and cost many times the work (BENCHMARKS.md, "a light, fast
start": the paper protocol's roads and the road-aware optimum's L-BFGS-B), and the split
changes the products' last bits with the core count. The policies' layers (a few hundred
cars by 16 units) are below OpenBLAS's threading threshold."""

from __future__ import annotations

from contextlib import AbstractContextManager


def one_blas_thread() -> AbstractContextManager:
    """A context in which the BLAS libraries loaded now (OpenBLAS, MKL, BLIS) run on one
    thread; the previous limits come back on exit. About 0.3 ms a call."""
    from threadpoolctl import threadpool_limits  # here: importing this module stays free

    return threadpool_limits(limits=1, user_api="blas")
