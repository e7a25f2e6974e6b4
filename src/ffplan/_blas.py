"""One BLAS thread, so that no result depends on the core count or the machine's load.

A multi-threaded BLAS (OpenBLAS picks its thread count from the cores it may use) splits a
matrix product's sums differently on one core and on two, and numpy's products then differ in
their last bits: the same scenario planned pinned to one core and on two gave two different
trajectory.csv files (``benchmarks/core_count.py``). ffplan's products are small (a few
hundred rows), where BLAS threads buy nothing, so every process that imports ffplan runs BLAS
on one thread. Pinocchio and coal parallelise over configurations with their own threads,
each configuration computed whole by one thread, which does not change a result.
"""

from __future__ import annotations

import numpy as np  # noqa: F401 - loads BLAS, whose thread pool is then limited
from threadpoolctl import threadpool_limits

threadpool_limits(limits=1, user_api="blas")
