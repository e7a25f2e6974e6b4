"""The minimum-norm Newton step on the path variables, in the path energy's metric.

Of the steps δ that cancel the equality residuals r to first order (J·δ = −r) the one of least
energy δᵀHδ is

    δ = −H⁻¹Jᵀ(JH⁻¹Jᵀ)⁻¹·r,

H the energy Hessian on the free variables (the goal shift is fixed for a joint goal). The
output polish (:func:`ffplan.optimize.polish.polish`) and the SQP's second-order correction
take this step; the QP metric (:func:`ffplan.optimize.subproblem.qp_metric`) holds its H.
"""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray, IntArray


def free_variables(K: int, n: int, free_goal: bool) -> IntArray:
    """Indices of the free variables among the K·n (the last row, the goal shift, only if free)."""
    free = np.ones((K, n), dtype=bool)
    if not free_goal:
        free[-1] = False
    return np.flatnonzero(free.reshape(-1))


def energy_hessian(Q: FloatArray, n: int, free_idx: IntArray) -> FloatArray:
    """Q ⊗ I_n on the free variables: the energy ΣXᵀQX of K·n variables (up to a factor 2)."""
    return np.asarray(np.kron(Q, np.eye(n))[np.ix_(free_idx, free_idx)], dtype=np.float64)


def min_norm_step(HiJt: FloatArray, J: FloatArray, r: FloatArray, free_idx: IntArray,
                  nx: int) -> FloatArray:
    """δ = −H⁻¹Jᵀ(JH⁻¹Jᵀ)⁻¹·r over all nx variables (zero on the fixed ones).

    Args:
        HiJt: H⁻¹Jᵀ (nf, m), however the caller factorises H (a solve or a kept inverse).
        J: (m, nf) the equality rows on the free variables.
        r: (m,) the residuals.
        free_idx: (nf,) the free variables among the nx.
        nx: the number of variables.

    Raises:
        numpy.linalg.LinAlgError: JH⁻¹Jᵀ is singular (rows that are not independent).
    """
    out = np.zeros(nx)
    out[free_idx] = -HiJt @ np.linalg.solve(J @ HiJt, r)
    return out
