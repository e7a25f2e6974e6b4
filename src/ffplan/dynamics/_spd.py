"""A small symmetric positive-definite solve for the compiled dynamics kernels."""

from __future__ import annotations

import math

from ffplan._jit import cached_njit


@cached_njit(boundscheck=False, error_model="numpy")
def spd_solve(A, r, k):
    """Solve A·x = r in place of ``r`` for the leading k × k block of SPD ``A`` (Cholesky).

    ``A`` is overwritten below its diagonal by the factor L (A = L·Lᵀ).
    """
    for j in range(k):
        d = A[j, j]
        for m in range(j):
            d -= A[j, m] * A[j, m]
        d = math.sqrt(d)
        A[j, j] = d
        for i in range(j + 1, k):
            e = A[i, j]
            for m in range(j):
                e -= A[i, m] * A[j, m]
            A[i, j] = e / d
    for i in range(k):  # L·y = r
        e = r[i]
        for m in range(i):
            e -= A[i, m] * r[m]
        r[i] = e / A[i, i]
    for i in range(k - 1, -1, -1):  # Lᵀ·x = y
        e = r[i]
        for m in range(i + 1, k):
            e -= A[m, i] * r[m]
        r[i] = e / A[i, i]
