"""The minimum-norm Newton iteration that closes a path's final residual: exact arrival's engine.

A path linear in its variables on the output samples, θ = θ₀ + Φ·x (bump coefficients, or
B-spline control points), ends with a residual r(x), replayed by the replay's own integration
scheme: the base attitude's, and the end effector's for the optimiser. Of the steps δ that
cancel it to first order (J·δ = −r) each iteration takes the one of least norm δᵀHδ in a metric
H,

    δ = −H⁻¹Jᵀ(JH⁻¹Jᵀ)⁻¹·r,

until ‖r‖ falls below the tolerance (:func:`newton`). The Jacobian is fixed or re-evaluated
after every step; the steps are full or backtracked until ‖r‖ falls, and capped per variable.

Two metrics: :class:`DiagonalMetric` (weights per variable; the tree planners' bump
coefficients, :mod:`.bump_correction`) and :class:`EnergyMetric` (a dense H such as the path
energy's, :func:`energy_hessian`; the optimiser's polish, :func:`ffplan.optimize.polish.polish`).
The SQP's second-order correction takes the same step, :func:`min_norm_step`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Protocol

import numpy as np

from ffplan._types import FloatArray, IntArray

#: r ↦ the step δ of least norm with J·δ = −r, for one Jacobian J
StepSolver = Callable[[FloatArray], FloatArray]


class Metric(Protocol):
    """The norm the Newton steps are the least of."""

    def step_solver(self, J: FloatArray) -> StepSolver:
        """The map r ↦ δ of least norm with J·δ = −r (J: (m, nx), the residual's Jacobian)."""
        ...


@dataclass(frozen=True)
class DiagonalMetric:
    """‖δ‖² = Σ (w_i·δ_i)²: the least-squares solve of the scaled J (also for a J of low rank).

    Attributes:
        w: (nx,) weight of each variable, > 0.
    """

    w: FloatArray

    def step_solver(self, J: FloatArray) -> StepSolver:
        """The map r ↦ −W⁻¹·(J W⁻¹)⁺·r."""
        Jw = J / self.w
        return lambda r: -np.asarray(np.linalg.lstsq(Jw, r, rcond=None)[0] / self.w)


class EnergyMetric:
    """‖δ‖² = δᵀHδ for a symmetric positive definite H, given as H (solved) or as H⁻¹ (kept)."""

    def __init__(self, H: FloatArray | None = None, H_inv: FloatArray | None = None) -> None:
        if (H is None) == (H_inv is None):
            raise ValueError("EnergyMetric takes H or H_inv, one of them")
        self.H, self.H_inv = H, H_inv

    def step_solver(self, J: FloatArray) -> StepSolver:
        """The map r ↦ −H⁻¹Jᵀ(JH⁻¹Jᵀ)⁻¹·r, H⁻¹Jᵀ formed once for J.

        The solver raises numpy.linalg.LinAlgError if JH⁻¹Jᵀ is singular (dependent rows).
        """
        if self.H_inv is not None:
            HiJt = np.asarray(self.H_inv @ J.T, dtype=np.float64)
        else:
            assert self.H is not None
            HiJt = np.asarray(np.linalg.solve(self.H, J.T), dtype=np.float64)
        return lambda r: least_energy_step(HiJt, J, r)


def least_energy_step(HiJt: FloatArray, J: FloatArray, r: FloatArray) -> FloatArray:
    """δ = −H⁻¹Jᵀ(JH⁻¹Jᵀ)⁻¹·r, from H⁻¹Jᵀ (nx, m) however H is factorised.

    Raises:
        numpy.linalg.LinAlgError: JH⁻¹Jᵀ is singular (rows that are not independent).
    """
    return np.asarray(-HiJt @ np.linalg.solve(J @ HiJt, r))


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
    """:func:`least_energy_step` over all nx variables (zero on the fixed ones).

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
    out[free_idx] = least_energy_step(HiJt, J, r)
    return out


def l2_norm(r: FloatArray) -> float:
    """The Euclidean norm ‖r‖₂."""
    return float(np.linalg.norm(r))


def max_norm(r: FloatArray) -> float:
    """The largest |r_i|."""
    return float(np.max(np.abs(r)))


class Stop(Enum):
    """Why :func:`newton` stopped."""

    CONVERGED = "converged"  # ‖r‖ < tol, or < accept_tol once the steps ran out
    MAX_STEPS = "max_steps"  # the steps ran out above accept_tol
    NO_DESCENT = "no_descent"  # no backtracked step lowered ‖r‖
    REJECTED = "rejected"  # the caller's check refused the point a step reached


@dataclass(frozen=True)
class NewtonOptions:
    """Settings of :func:`newton`.

    Attributes:
        tol: ‖r‖ below which the iteration has converged (units of r).
        max_steps: Newton steps at most.
        accept_tol: ‖r‖ below which the point is still accepted when the steps run out
            (None: tol).
        norm: the size ‖r‖ of a residual (:func:`l2_norm`, :func:`max_norm`).
        max_step: largest |δ_i| of one step (units of x); a longer step is scaled down.
        backtracks: 0: full steps; otherwise the step is halved until ‖r‖ falls, trying at
            most this many lengths.
    """

    tol: float
    max_steps: int
    accept_tol: float | None = None
    norm: Callable[[FloatArray], float] = l2_norm
    max_step: float = np.inf
    backtracks: int = 0


@dataclass(frozen=True)
class NewtonResult:
    """Outcome of :func:`newton`.

    Attributes:
        x: the last point; r: its residual; J: the last Jacobian evaluated.
        steps: steps taken.
        iterations: iterations begun, each with its convergence test (one more than the steps
            when the last test found convergence or the last step found no descent).
        stop: why it stopped.
    """

    x: FloatArray
    r: FloatArray
    J: FloatArray
    steps: int
    iterations: int
    stop: Stop

    @property
    def converged(self) -> bool:
        """Whether the residual met the tolerance (or the acceptance once the steps ran out)."""
        return self.stop is Stop.CONVERGED


def newton(x0: FloatArray, residual: Callable[[FloatArray], FloatArray],
           jacobian: FloatArray | Callable[[FloatArray, FloatArray], FloatArray],
           metric: Metric, options: NewtonOptions,
           reject: Callable[[FloatArray], bool] | None = None) -> NewtonResult:
    """Minimum-norm Newton steps from x0 until the residual meets the tolerance.

    Args:
        x0: (nx,) the start.
        residual: x ↦ r (m,).
        jacobian: dr/dx (m, nx), fixed; or (x, r) ↦ dr/dx, evaluated at x0 and after each step.
        metric: the norm each step is the least of.
        options: tolerances, step count, line search.
        reject: x ↦ whether the point a step reached is refused (then the iteration stops).
    """
    o = options
    accept_tol = o.tol if o.accept_tol is None else o.accept_tol
    x = np.array(x0, dtype=float)
    r = residual(x)
    J = jacobian(x, r) if callable(jacobian) else jacobian
    solve = metric.step_solver(J)
    size = o.norm(r)
    for k in range(1, o.max_steps + 1):
        if size < o.tol:
            return NewtonResult(x, r, J, k - 1, k, Stop.CONVERGED)
        step = solve(r)
        big = np.max(np.abs(step))
        if big > o.max_step:
            step *= o.max_step / big
        if o.backtracks == 0:
            x = x + step
            r = residual(x)
        else:
            for _ in range(o.backtracks):
                trial = x + step
                r_t = residual(trial)
                if o.norm(r_t) < size:
                    x, r = trial, r_t
                    break
                step *= 0.5
            else:
                return NewtonResult(x, r, J, k - 1, k, Stop.NO_DESCENT)
        size = o.norm(r)
        if reject is not None and reject(x):
            return NewtonResult(x, r, J, k, k, Stop.REJECTED)
        if callable(jacobian):
            J = jacobian(x, r)
            solve = metric.step_solver(J)
    stop = Stop.CONVERGED if size < accept_tol else Stop.MAX_STEPS
    return NewtonResult(x, r, J, o.max_steps, o.max_steps, stop)
