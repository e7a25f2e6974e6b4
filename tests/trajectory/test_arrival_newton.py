"""The minimum-norm Newton engine of exact arrival on residuals with a known solution.

r(x) = y + γ·y² − b with y = A·x: every root has A·x = y*, y* the root of y + γy² = b near 0
(per row), and each Newton step lies in the range of H⁻¹Aᵀ, so from x0 = 0 the iteration must
end at the root of least norm in the metric, x* = H⁻¹Aᵀ(AH⁻¹Aᵀ)⁻¹·y*.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import null_space

from ffplan._types import FloatArray
from ffplan.trajectory.arrival_newton import (
    DiagonalMetric,
    EnergyMetric,
    Metric,
    NewtonOptions,
    Stop,
    max_norm,
    newton,
)

M, NX, GAMMA = 3, 7, 0.3


def _case(seed: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """(A, b, H SPD, w > 0) of a random problem."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(M, NX))
    b = rng.uniform(-0.5, 0.5, size=M)
    L = rng.normal(size=(NX, NX))
    return A, b, L @ L.T + NX * np.eye(NX), rng.uniform(0.5, 3.0, size=NX)


def _residual(A: FloatArray, b: FloatArray):  # noqa: ANN202
    def r(x: FloatArray) -> FloatArray:
        y = A @ x
        return np.asarray(y + GAMMA * y**2 - b)

    def jac(x: FloatArray, r: FloatArray) -> FloatArray:
        return np.asarray((1.0 + 2.0 * GAMMA * (A @ x))[:, None] * A)

    return r, jac


def _least_norm_root(A: FloatArray, b: FloatArray, H: FloatArray) -> FloatArray:
    y_star = (-1.0 + np.sqrt(1.0 + 4.0 * GAMMA * b)) / (2.0 * GAMMA)
    HiAt = np.linalg.solve(H, A.T)
    return np.asarray(HiAt @ np.linalg.solve(A @ HiAt, y_star))


def _metrics(H: FloatArray, w: FloatArray) -> list[tuple[Metric, FloatArray]]:
    """Each metric with its H: a dense H solved, the same kept as H⁻¹, and diag(w²)."""
    return [(EnergyMetric(H=H), H), (EnergyMetric(H_inv=np.linalg.inv(H)), H),
            (DiagonalMetric(w), np.diag(w**2))]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_iteration_ends_at_the_root_of_least_norm(seed: int) -> None:
    A, b, H, w = _case(seed)
    r, jac = _residual(A, b)
    for metric, H_m in _metrics(H, w):
        x_star = _least_norm_root(A, b, H_m)
        # re-evaluated Jacobian with backtracking: quadratic convergence
        updated = newton(np.zeros(NX), r, jac, metric,
                         NewtonOptions(1e-13, 20, backtracks=12))
        assert updated.stop is Stop.CONVERGED and updated.steps <= 8
        assert updated.iterations == updated.steps + 1
        np.testing.assert_allclose(updated.x, x_star, atol=1e-11)
        # the Jacobian at x0 kept (full steps): slower, to the same point
        fixed = newton(np.zeros(NX), r, jac(np.zeros(NX), r(np.zeros(NX))), metric,
                       NewtonOptions(1e-13, 200))
        assert fixed.converged and fixed.steps > updated.steps
        np.testing.assert_allclose(fixed.x, x_star, atol=1e-11)
        assert np.linalg.norm(r(fixed.x)) < 1e-13


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_step_on_a_linear_residual_is_the_least_norm_solution(seed: int) -> None:
    """min δᵀHδ s.t. A·δ = −r: the KKT solution; any other solution adds a null-space move."""
    A, b, H, w = _case(seed)
    x0 = np.random.default_rng(seed + 10).normal(size=NX)
    r0 = A @ x0 - b
    for metric, H_m in _metrics(H, w):
        out = newton(x0, lambda x: A @ x - b, A, metric, NewtonOptions(1e-12, 1))
        delta = out.x - x0
        kkt = np.block([[H_m, A.T], [A, np.zeros((M, M))]])
        expected = np.linalg.solve(kkt, np.r_[np.zeros(NX), -r0])[:NX]
        np.testing.assert_allclose(delta, expected, rtol=1e-10, atol=1e-12)
        assert np.max(np.abs(out.r)) < 1e-12 and out.steps == 1
        N = null_space(A)
        assert np.linalg.norm(N.T @ (H_m @ delta)) < 1e-10 * np.linalg.norm(H_m @ delta)


def test_a_singular_jacobian_raises_in_the_energy_metric() -> None:
    A, b, H, _ = _case(3)
    J = np.vstack([A[:2], A[:1]])  # the third row repeats the first
    with pytest.raises(np.linalg.LinAlgError):
        newton(np.zeros(NX), lambda x: J @ x - b, J, EnergyMetric(H=H), NewtonOptions(1e-12, 3))


def test_a_wrong_jacobian_stops_without_descent_and_a_refused_point_stops_the_iteration() -> None:
    A, b, H, _ = _case(4)
    r, jac = _residual(A, b)
    metric = EnergyMetric(H=H)
    uphill = newton(np.zeros(NX), r, -A, metric, NewtonOptions(1e-12, 10, backtracks=12))
    assert uphill.stop is Stop.NO_DESCENT and uphill.steps == 0 and uphill.iterations == 1
    assert np.all(uphill.x == 0.0)
    bound = 0.5 * np.max(np.abs(_least_norm_root(A, b, H)))
    refused = newton(np.zeros(NX), r, jac, metric, NewtonOptions(1e-12, 10, backtracks=12),
                     reject=lambda x: bool(np.max(np.abs(x)) > bound))
    assert refused.stop is Stop.REJECTED and np.max(np.abs(refused.x)) > bound
    assert refused.steps == refused.iterations >= 1


def test_the_step_cap_and_the_acceptance_once_the_steps_run_out() -> None:
    A, b, H, _ = _case(5)
    r, jac = _residual(A, b)
    metric = EnergyMetric(H=H)
    capped = newton(np.zeros(NX), r, jac, metric,
                    NewtonOptions(1e-12, 1, max_step=1e-3, backtracks=12))
    assert capped.steps == 1 and np.max(np.abs(capped.x)) == pytest.approx(1e-3, rel=1e-12)
    J0 = jac(np.zeros(NX), r(np.zeros(NX)))
    left = np.max(np.abs(newton(np.zeros(NX), r, J0, metric, NewtonOptions(0.0, 2)).r))
    assert left > 1e-6  # two steps with the Jacobian kept leave this much
    for accept, stop in ((0.5 * left, Stop.MAX_STEPS), (2.0 * left, Stop.CONVERGED)):
        out = newton(np.zeros(NX), r, J0, metric,
                     NewtonOptions(1e-12, 2, accept_tol=accept, norm=max_norm))
        assert out.stop is stop and out.steps == out.iterations == 2
