"""TOPP-RA's side of :mod:`ffplan.trajectory.time_optimal` (imported only when it runs).

``toppra`` imports matplotlib (about a second), so the uniform timing never loads it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from toppra.algorithm import TOPPRA
from toppra.constraint import (
    DiscretizationType,
    JointVelocityConstraint,
    LinearConstraint,
)
from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

from ffplan._types import FloatArray

#: a joint rate (rad/s) that stands for "no limit" in TOPP-RA's velocity constraint
NO_RATE_LIMIT = 1e8


class TorqueConstraint(LinearConstraint):
    """|a·σ̈ + b·σ̇²| ≤ τ_max at the rows: toppra's canonical linear form, F and g identical.

    Interpolation scheme: each interval's σ̈ is checked at both of its ends.
    """

    def __init__(self, a: FloatArray, b: FloatArray, limits: FloatArray) -> None:
        super().__init__()
        self.set_discretization_type(DiscretizationType.Interpolation)
        self.identical = True
        self.a, self.b = a, b
        self.dof = a.shape[1]
        self.F = np.vstack([np.eye(self.dof), -np.eye(self.dof)])
        self.g = np.concatenate([limits, limits])

    def compute_constraint_params(self, path: Any, gridpoints: FloatArray) -> Any:
        """(a, b, c, F, g, ubound, xbound) of the interpolation scheme (no constant term)."""
        return canlinear_colloc_to_interpolate(self.a, self.b, np.zeros_like(self.a), self.F,
                                               self.g, None, None, gridpoints, identical=True)


class RowsPath:
    """The path as toppra asks for it: dθ/dσ at its own grid (the velocity constraint's)."""

    def __init__(self, sigma: FloatArray, d_theta: FloatArray) -> None:
        self.sigma, self.d_theta = sigma, d_theta
        self.dof = d_theta.shape[1]
        self.path_interval = np.array([sigma[0], sigma[-1]])

    def __call__(self, s: Any, order: int = 0) -> FloatArray:
        """dθ/dσ at the grid; anything else is not asked by these constraints."""
        if order != 1 or not np.array_equal(np.asarray(s), self.sigma):
            raise ValueError("the rows' path is evaluated at its own grid, first order only")
        return self.d_theta


def squared_path_rates(sigma: FloatArray, d_theta: FloatArray, a: FloatArray, b: FloatArray,
                       torque_limits: FloatArray, velocity_limits: FloatArray) -> FloatArray:
    """σ̇² at the rows σ, at rest at both ends, within the torque and joint-rate limits.

    Raises:
        ValueError: TOPP-RA finds no timing (the path is uncontrollable, or badly conditioned).
    """
    rates = np.where(np.isfinite(velocity_limits), velocity_limits, NO_RATE_LIMIT)
    constraints = [TorqueConstraint(a, b, np.asarray(torque_limits, dtype=float)),
                   JointVelocityConstraint(np.asarray(rates, dtype=float))]
    algo = TOPPRA(constraints, RowsPath(sigma, d_theta), gridpoints=sigma,
                  solver_wrapper="seidel")
    _, sd, _ = algo.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        raise ValueError(f"TOPP-RA found no timing of the path's {sigma.size} rows within the "
                         "limits")
    x = np.asarray(sd, dtype=float) ** 2
    x[0] = x[-1] = 0.0
    return np.asarray(x)
