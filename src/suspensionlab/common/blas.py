"""One BLAS thread for the package's small matrix products.

numpy's OpenBLAS starts one thread per core and splits even a (1, 500) × (500, 1001)
product between them. On a machine whose cores other processes also use, those threads
spin waiting for each other and cost many times the work: on this project's 2 shared
cores (load average 8), the seed's 50 class-E roads of the paper protocol took 0.80 CPU-s
with OpenBLAS's default threads and 0.02 CPU-s with one (`roads.paper`), and one L-BFGS-B
stage of the road-aware optimum 7.2 s of 8.7 in ``setulb`` against 0.56 s with one
(`agents.oracle.lbfgs`). The policies' layers (a few hundred cars by 16 units) are below
OpenBLAS's threading threshold: one thread or the default made no difference there.
"""

from __future__ import annotations

from contextlib import AbstractContextManager


def one_blas_thread() -> AbstractContextManager:
    """A context in which the BLAS libraries loaded now (OpenBLAS, MKL, BLIS) run on one
    thread; the previous limits come back on exit. About 0.3 ms a call."""
    from threadpoolctl import threadpool_limits  # here: importing this module stays free

    return threadpool_limits(limits=1, user_api="blas")
