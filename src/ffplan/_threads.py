"""How many threads a plan uses: one, unless it is asked for more.

A plan's batched calls (Pinocchio's ``abaInParallel`` and ``computeCollisionsInParallel``,
numba's parallel nearest-neighbour queries) split each batch over their threads and wait for
the last one at the end of every call, thousands of times a second. When the machine has fewer
free cores than threads, a descheduled thread stalls every call: on this 2-core machine a
two-thread plan beside one busy process was slower than the same plan pinned to one core
(``python benchmarks/contention.py``). So a plan runs on one thread, and ffplan parallelises
across processes instead: a campaign's workers and the benchmarks each run single-threaded
plans side by side. ``ffplan plan --threads N`` asks for more on an otherwise idle machine.

No result depends on the thread count: each configuration, each propagated row and each
nearest-neighbour query is computed whole by one thread, and how a batch is split does not
depend on the count (``tests/planning/test_thread_count.py``).
"""

from __future__ import annotations

import os

#: threads of a plan's batched calls when none is asked for
DEFAULT_THREADS = 1
#: the most threads a plan may ask for (``--threads``)
MAX_THREADS = 256


def available_cores() -> int:
    """The cores this process may run on (its affinity mask: ``taskset`` narrows it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def plan_threads(n_threads: int | None = None) -> int:
    """The threads a plan uses: ``n_threads``, or :data:`DEFAULT_THREADS` when it is None.

    Raises:
        ValueError: ``n_threads`` is not an integer in [1, MAX_THREADS].
    """
    if n_threads is None:
        return DEFAULT_THREADS
    if isinstance(n_threads, bool) or not isinstance(n_threads, int) or \
            not 1 <= n_threads <= MAX_THREADS:
        raise ValueError(f"threads must be an integer from 1 to {MAX_THREADS}, "
                         f"got {n_threads!r}")
    return n_threads
