"""How many threads the BLAS libraries may use where the package runs many small products.

The path cost and the planner's polish make thousands of small matrix
products; OpenBLAS splits the larger of them over threads, and on a machine
whose cores are busy those threads wait for each other: a plan that takes
1.3 s with one BLAS thread took 12 s with two on a loaded two-core machine.
Worker processes share the cores with each other in the same way.
`threadpoolctl <https://github.com/joblib/threadpoolctl>`_ sets the limit on
every BLAS library loaded in the process (numpy's and scipy's OpenBLAS, MKL,
BLIS) and restores it after.
"""

from __future__ import annotations

import os
from typing import Any

__all__ = ["blas_threads_limited", "cores_per_worker"]


def blas_threads_limited(limit: int = 1) -> Any:
    """A context manager under which BLAS libraries use at most ``limit`` threads.

    Examples
    --------
    >>> import numpy as np
    >>> with blas_threads_limited(1):
    ...     float((np.ones((2, 2)) @ np.ones((2, 2)))[0, 0])
    2.0
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=limit, user_api="blas")


def cores_per_worker(workers: int) -> int:
    """The cores this process may use, shared out over ``workers`` processes (at least 1).

    Examples
    --------
    >>> cores_per_worker(10**6)
    1
    """
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return max(1, cores // max(1, int(workers)))
