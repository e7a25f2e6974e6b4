"""The path energy's quadrature: positive definite and close for any number of control points."""

from __future__ import annotations

import numpy as np
import pytest

from ffplan.optimize.path import SplinePath


# 562 free points (the case that once left knot spans without nodes) takes 6 s: in the slow set
@pytest.mark.parametrize("n_free", [12, 60, 300, pytest.param(562, marks=pytest.mark.slow)])
def test_the_energy_matrix_is_the_exact_energy_and_positive_definite(n_free):
    """Σ XᵀQX + 2BᵀX + c against a dense trapezoid of ∫‖θ'‖² + 1e-3·∫‖θ''‖² du."""
    rng = np.random.default_rng(n_free)
    path = SplinePath(np.array([0.2, -0.4]), np.array([1.0, 0.5]), n_free)
    Q, B = path.energy_matrices()
    assert np.linalg.eigvalsh(Q).min() > 0.0  # 562 free points once left spans without nodes
    X = 0.3 * rng.normal(size=(path.K, 2))
    X[-1] = 0.0
    u = np.linspace(0.0, 1.0, 200 * path.K + 1)  # 200 samples per knot span: the trapezoid to 1e-4
    smp = path.sample(u)
    d1 = smp.dtheta(X)
    h = u[1] - u[0]
    d2 = np.gradient(d1, h, axis=0)
    f = np.sum(d1**2, axis=1) + 1e-3 * np.sum(d2**2, axis=1)
    dense = float(np.sum(0.5 * (f[1:] + f[:-1])) * h)
    X0 = np.zeros_like(X)
    quad = float(np.sum(X * (Q @ X)) + 2.0 * np.sum(B * X))
    quad0 = float(np.sum(X0 * (Q @ X0)))  # c cancels in the difference with X = 0
    smp0 = smp.dtheta(X0)
    f0 = np.sum(smp0**2, axis=1) + 1e-3 * np.sum(np.gradient(smp0, h, axis=0) ** 2, axis=1)
    dense0 = float(np.sum(0.5 * (f0[1:] + f0[:-1])) * h)
    # the global Gauss–Legendre rule is not exact across knots: within 1 %
    assert quad - quad0 == pytest.approx(dense - dense0, rel=1e-2)
