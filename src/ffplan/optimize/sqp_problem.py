"""What the SQP reads from a problem: the interface :func:`~.sqp.solve_sqp` is written against.

The variables are X (K, n): K − 1 free control points and, as the last row, a shift Δg of the
goal control point ``goal_joints`` (zero unless ``free_goal``: X0 must have it so). The objective is
the quadratic energy of ``path.energy_matrices``; the constraints are the equality residuals
``r_att`` (d ≥ 1 rows) and ``r_ee`` (e ≥ 0 rows), and per pair of ``clearance``, the
inequalities ``prox.distance`` ≥ a margin at the rows the problem reports; the problem
evaluates them at X and linearises them. The control points stay within ``lower_limits`` and
``upper_limits`` (box constraints).

:class:`~.problem.SteerProblem` is such a problem (the spline path of a free-floating robot);
``tests/optimize/test_sqp.py`` solves small abstract ones with known optima, as crocoddyl tests
its solvers on LQR models.
"""

from __future__ import annotations

from typing import Protocol, TypeVar

from ffplan._types import FloatArray, IntArray


class SQPRows(Protocol):
    """The clearance rows of an evaluation (:class:`~.clearance.Proximity` is one)."""

    @property
    def sample(self) -> IntArray:
        """(m,) sample index of each row."""

    @property
    def pair(self) -> IntArray:
        """(m,) pair index of each row (into the problem's ``clearance.n_pairs``)."""

    @property
    def distance(self) -> FloatArray:
        """(m,) clearance of each row (m)."""

    @property
    def min_per_sample(self) -> FloatArray:
        """(N,) smallest clearance at each sample (what the result reports)."""


class SQPEvaluation(Protocol):
    """A problem evaluated at X (:class:`~.problem.Evaluation` is one)."""

    @property
    def X(self) -> FloatArray:
        """(K, n) the variables evaluated."""

    @property
    def theta(self) -> FloatArray:
        """(N, n) the path at the samples (the grid refinement measures its steps)."""

    @property
    def r_att(self) -> FloatArray:
        """(d,) attitude residual (rad), d ≥ 1."""

    @property
    def r_ee(self) -> FloatArray:
        """(e,) end-effector residual (m, rad), e ≥ 0."""

    @property
    def prox(self) -> SQPRows:
        """The clearance rows."""


class SQPPath(Protocol):
    """The variables' shape and the energy (:class:`~.path.SplinePath` is one)."""

    @property
    def K(self) -> int:
        """Rows of X: the free control points and the goal shift."""

    @property
    def n_joints(self) -> int:
        """Columns of X."""

    def energy_matrices(self) -> tuple[FloatArray, FloatArray]:
        """Q (K, K) and B (K, n): energy Σ_j X_jᵀQX_j + 2·Σ_j B_jᵀX_j (Q positive definite)."""
        ...


class SQPPairs(Protocol):
    """The pairs of the clearance constraints (:class:`~.clearance.ClearanceModel` is one)."""

    @property
    def n_pairs(self) -> int:
        """Number of pairs (the margins are given per pair)."""

    def reset(self) -> None:
        """Forget what earlier evaluations cached (called when a solve starts)."""
        ...


class SQPModel(Protocol):
    """What does not change with the iterate: the energy, the bounds, the pairs, the samples."""

    @property
    def path(self) -> SQPPath:
        """The variables' shape and the energy."""

    @property
    def lower_limits(self) -> FloatArray:
        """(n,) lower bound of every control point (rad)."""

    @property
    def upper_limits(self) -> FloatArray:
        """(n,) upper bound of every control point (rad)."""

    @property
    def goal_joints(self) -> FloatArray:
        """(n,) the goal control point that the last row of X shifts."""

    @property
    def free_goal(self) -> bool:
        """Whether the goal shift is a variable (else the last row of X is held at zero)."""

    @property
    def clearance(self) -> SQPPairs | None:
        """The pairs, or None when there are no clearance constraints."""

    @property
    def u(self) -> FloatArray:
        """(N,) path parameters of the constraint samples."""

    def set_samples(self, u: FloatArray) -> None:
        """Evaluate the constraints at the samples u from now on."""
        ...


#: the evaluation type of a problem
EvaluationT = TypeVar("EvaluationT", bound=SQPEvaluation)


class SQPProblem(SQPModel, Protocol[EvaluationT]):
    """A problem :func:`~.sqp.solve_sqp` solves: its evaluation at X and the linearisation."""

    def evaluate(self, X: FloatArray) -> EvaluationT:
        """The residuals and the clearance rows at X (K, n)."""
        ...

    def linearise(self, ev: EvaluationT, rows: IntArray
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Jacobians (d, K·n), (e, K·n), (len(rows), K·n) wrt X flattened row-major.

        Args:
            ev: an evaluation of this problem.
            rows: the clearance rows to differentiate (indices into ``ev.prox``).
        """
        ...
