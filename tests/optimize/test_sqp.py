"""The SQP on small abstract problems with known optima, as crocoddyl tests its solvers on LQR.

Every problem here is a minimum-energy spline path of two "joints" (``SplinePath``'s energy,
no robot): a linear or curved "attitude" equality of the whole path, an "end-effector" equality
of the goal shift, and "clearance" rows that are affine in the path. Each implements
:class:`~ffplan.optimize.sqp_problem.SQPProblem`. The optima of the linear ones are the
solutions of their KKT systems, which the SQP must reach in one QP.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.linalg import null_space

from ffplan.optimize.path import SplinePath
from ffplan.optimize.sqp import SQPOptions, _second_order_correction, solve_sqp
from ffplan.optimize.subproblem import (
    Merit,
    QPReuse,
    QPWeights,
    linearise,
    qp_metric,
    qp_step,
    select_rows,
)
from ffplan.trajectory.arrival_newton import energy_hessian, free_variables, min_norm_step

START, GOAL = np.array([0.0, 0.0]), np.array([1.0, 0.5])
N_FREE = 4
U = np.linspace(0.0, 1.0, 21)


@dataclass(frozen=True)
class Rows:
    """Clearance rows (the SQPRows protocol)."""

    sample: np.ndarray
    pair: np.ndarray
    distance: np.ndarray
    min_per_sample: np.ndarray


@dataclass(frozen=True)
class Point:
    """An evaluation (the SQPEvaluation protocol), with its Jacobians."""

    X: np.ndarray
    theta: np.ndarray
    r_att: np.ndarray
    r_ee: np.ndarray
    prox: Rows
    J_att: np.ndarray
    J_ee: np.ndarray
    J_d: np.ndarray


class Pairs:
    """The pairs (the SQPPairs protocol); counts the resets."""

    def __init__(self, n_pairs: int) -> None:
        self.n_pairs = n_pairs
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1


#: X → (residuals, Jacobian rows (·, K·n))
Residual = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


class PathProblem:
    """A minimum-energy path with the given residuals (the SQPProblem protocol).

    Args:
        att: the "attitude" equality rows (at least one).
        ee: the "end-effector" rows (None: none).
        clear: (sample, pair, X → (distance, Jacobian)) the clearance rows (None: none).
        n_pairs: pairs of the clearance rows.
        free_goal: the goal shift (last row of X) is a variable.
        limit: |control point| bound (rad).
    """

    def __init__(self, att: Residual, ee: Residual | None = None,
                 clear: tuple[np.ndarray, np.ndarray, Residual] | None = None,
                 n_pairs: int = 1, free_goal: bool = False, limit: float = 3.0) -> None:
        self.path = SplinePath(START, GOAL, N_FREE)
        self.att, self.ee, self.clear = att, ee, clear
        self.lower_limits = np.full(2, -limit)
        self.upper_limits = np.full(2, limit)
        self.goal_joints = GOAL
        self.free_goal = free_goal
        self.clearance = Pairs(n_pairs) if clear is not None else None
        self.set_samples(U)
        self.evaluations = 0

    def set_samples(self, u: np.ndarray) -> None:
        self.u = u
        self.smp = self.path.sample(u)

    def evaluate(self, X: np.ndarray) -> Point:
        self.evaluations += 1
        nx = X.size
        r_att, J_att = self.att(X)
        r_ee, J_ee = self.ee(X) if self.ee is not None else (np.zeros(0), np.zeros((0, nx)))
        theta = self.smp.theta(X)
        if self.clear is not None:
            sample, pair, dist = self.clear
            d, J_d = dist(X)
            mins = np.full(self.u.size, np.inf)
            np.minimum.at(mins, sample, d)
            prox = Rows(sample, pair, d, mins)
        else:
            J_d = np.zeros((0, nx))
            prox = Rows(np.zeros(0, int), np.zeros(0, int), np.zeros(0),
                        np.full(self.u.size, np.inf))
        return Point(X, theta, r_att, r_ee, prox, J_att, J_ee, J_d)

    def linearise(self, ev: Point, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return ev.J_att, ev.J_ee, ev.J_d[rows]


def path_mean_row(c: np.ndarray) -> tuple[np.ndarray, float]:
    """(J, constant) of c·mean_u θ(u) = J·vec(X) + constant: a linear functional of the path."""
    smp = SplinePath(START, GOAL, N_FREE).sample(U)
    J = np.outer(smp.phi.mean(axis=0), c).reshape(-1)
    return J, float(c @ smp.theta0.mean(axis=0))


def sample_row(c: np.ndarray, s: int) -> tuple[np.ndarray, float]:
    """(J, constant) of c·θ(u_s), the path at one sample."""
    smp = SplinePath(START, GOAL, N_FREE).sample(U)
    return np.outer(smp.phi[s], c).reshape(-1), float(c @ smp.theta0[s])


def affine(rows: list[tuple[np.ndarray, float]], targets: list[float]) -> Residual:
    """The residuals J_i·vec(X) + constant_i − target_i."""
    J = np.array([r[0] for r in rows])
    b = np.array([r[1] - t for r, t in zip(rows, targets, strict=True)])
    return lambda X: (J @ X.reshape(-1) + b, J)


def energy(path: SplinePath, X: np.ndarray) -> float:
    Q, B = path.energy_matrices()
    return float(np.sum(X * (Q @ X)) + 2.0 * np.sum(B * X))


def kkt(path: SplinePath, A: np.ndarray, b: np.ndarray, pull: np.ndarray | None = None
        ) -> tuple[np.ndarray, np.ndarray]:
    """(X, λ) minimising E − pullᵀx subject to A·vec(X) + b = 0, the goal shift held at 0.

    The stationarity of the Lagrangian E − pullᵀx + λᵀ(A x + b) with E = xᵀ(Q ⊗ I)x + 2·bᴱᵀx.
    """
    Q, B = path.energy_matrices()
    n = path.n_joints
    free = np.arange((path.K - 1) * n)  # every row but the goal shift
    H = 2.0 * np.kron(Q, np.eye(n))[np.ix_(free, free)]
    Af = A[:, free]
    m = A.shape[0]
    KKT = np.block([[H, Af.T], [Af, np.zeros((m, m))]])
    g = -2.0 * B.reshape(-1)[free] + (pull[free] if pull is not None else 0.0)
    sol = np.linalg.solve(KKT, np.r_[g, -b])
    X = np.zeros((path.K, n))
    X[:-1] = sol[: free.size].reshape(-1, n)
    return X, sol[free.size :]


def energy_gradient(path: SplinePath, X: np.ndarray) -> np.ndarray:
    Q, B = path.energy_matrices()
    return (2.0 * (Q @ X + B)).reshape(-1)


C_ATT = np.array([1.0, -1.0])  # the "attitude" turns with θ₁ − θ₂


def test_an_equality_constrained_qp_is_solved_in_one_step_at_its_kkt_point():
    """min E s.t. c·mean θ = ψ: one QP from the straight path, the KKT solution to 1e-10."""
    row = path_mean_row(C_ATT)
    psi = row[1] + 0.3  # the straight path (X = 0's offset + its Greville points) misses it
    prob = PathProblem(affine([row], [psi]))
    X0 = prob.path.straight()
    assert abs(prob.evaluate(X0).r_att[0]) > 0.05  # an infeasible start
    res = solve_sqp(prob, X0)
    X_star, lam = kkt(prob.path, row[0][None], np.array([row[1] - psi]))
    assert res.feasible and res.iterations == 1
    assert abs(res.evaluation.r_att[0]) < 1e-12
    assert np.max(np.abs(res.X - X_star)) < 1e-10
    # multiplier-free: the energy gradient on the free variables lies in the constraint's row
    # space (no feasible direction lowers the energy)
    free = slice(0, (prob.path.K - 1) * 2)
    N = null_space(row[0][None, free])
    g = energy_gradient(prob.path, res.X)[free]
    assert np.linalg.norm(N.T @ g) < 1e-8 * np.linalg.norm(g)
    assert abs(lam[0]) > 0.1  # the constraint costs energy: the test is not trivial
    assert energy(prob.path, res.X) > energy(prob.path, X0)
    assert prob.clearance is None and res.min_clearance_m == np.inf


WALL_B = 0.0  # the wall: θ₂(½) ≤ −(WALL_B + margin)


def wall_problem() -> tuple[PathProblem, tuple[np.ndarray, float], tuple[np.ndarray, float],
                            float]:
    """The attitude equality and a wall: d = −θ₂(u=½) − WALL_B ≥ margin (one row of pair 0).

    Returns:
        (problem, attitude row, wall row, ψ): rows as (J, constant) of c·θ.
    """
    att = path_mean_row(C_ATT)
    psi = att[1] + 0.3
    s = U.size // 2
    wall = sample_row(np.array([0.0, -1.0]), s)
    clear = (np.array([s]), np.array([0]), affine([wall], [WALL_B]))
    return PathProblem(affine([att], [psi]), clear=clear), att, wall, psi


def test_an_active_clearance_row_holds_at_its_margin_at_the_kkt_point():
    """The wall is violated at the equality's own optimum; the SQP's point lies on it."""
    margin = 0.01
    prob, att, wall, psi = wall_problem()
    X_eq, _ = kkt(prob.path, att[0][None], np.array([att[1] - psi]))
    assert wall[0] @ X_eq.reshape(-1) + wall[1] - WALL_B < margin - 0.05  # it would cut the wall
    res = solve_sqp(prob, prob.path.straight(), SQPOptions(margin_m=margin))
    A = np.array([att[0], wall[0]])
    X_star, lam = kkt(prob.path, A, np.array([att[1] - psi, wall[1] - WALL_B - margin]))
    d = res.evaluation.prox.distance[0]
    assert res.feasible
    assert d == pytest.approx(margin, abs=1e-12)  # active
    assert abs(res.evaluation.r_att[0]) < 1e-12
    assert np.max(np.abs(res.X - X_star)) < 1e-10
    # the wall row d − margin ≥ 0 enters the Lagrangian as λ·(d − margin) with λ ≤ 0: it
    # pushes (a touching but inactive row would have λ = 0)
    assert lam[1] < -0.1
    assert res.min_clearance_m == pytest.approx(d)
    assert prob.clearance is not None and prob.clearance.resets == 1


def test_a_wall_along_the_path_holds_at_the_optimum_of_the_full_qp():
    """Rows at 15 samples of which the QPs keep a few: the point is the KKT point of them all.

    A convex QP's KKT point with multipliers of the right sign is its global optimum: the
    active rows as equalities give X back, and they push (λ < 0).
    """
    margin = 0.01
    att = path_mean_row(C_ATT)
    psi = att[1] + 0.3
    samples = np.arange(3, 18)
    walls = [sample_row(np.array([0.0, -1.0]), s) for s in samples]  # θ₂ ≤ 0.05 − margin
    clear = (samples, np.zeros(samples.size, int), affine(walls, [-0.05] * samples.size))
    prob = PathProblem(affine([att], [psi]), clear=clear)
    assert np.min(prob.evaluate(prob.path.straight()).prox.distance) < -0.3
    res = solve_sqp(prob, prob.path.straight(), SQPOptions(margin_m=margin))
    d = res.evaluation.prox.distance
    assert res.feasible and np.all(d >= margin - 1e-12)
    active = np.flatnonzero(d < margin + 1e-9)
    assert 1 <= active.size < samples.size
    A = np.array([att[0]] + [walls[i][0] for i in active])
    b = np.r_[att[1] - psi, [walls[i][1] + 0.05 - margin for i in active]]
    X_star, lam = kkt(prob.path, A, b)
    assert np.max(np.abs(res.X - X_star)) < 1e-10
    assert np.all(lam[1:] < 0.0)


@pytest.mark.parametrize("weight, where", [(0.001, "margin"), (0.0023, "between"),
                                           (0.003, "soft")])
def test_the_soft_clearance_is_bought_while_a_metre_costs_less_energy_than_its_weight(
        weight, where):
    """From the hard optimum, the soft shortfall (weight per mm) pulls the path off the wall.

    Without the hard and soft rows, E − (weight / 1 mm)·d is smallest at the ``d`` of a KKT
    system; the solve ends there when that lies between the margin and the soft clearance, at
    the nearer one otherwise (the QP's 1e-8 weight on its slacks moves it by ~2e-5 m).
    """
    margin, soft = 0.01, 0.05
    prob, att, wall, psi = wall_problem()
    hard = solve_sqp(prob, prob.path.straight(), SQPOptions(margin_m=margin))
    slope = weight / 1e-3  # energy per metre of clearance
    X_lin, _ = kkt(prob.path, att[0][None], np.array([att[1] - psi]), pull=slope * wall[0])
    d_lin = wall[0] @ X_lin.reshape(-1) + wall[1] - WALL_B
    assert {"margin": d_lin < margin, "between": margin < d_lin < soft,
            "soft": d_lin > soft}[where]
    res = solve_sqp(prob, hard.X, SQPOptions(margin_m=margin, soft_m=soft, soft_weight=weight,
                                             restoration=False, energy_rtol=1e-6))
    d = res.evaluation.prox.distance[0]
    assert res.feasible and abs(res.evaluation.r_att[0]) < 1e-12
    if where == "between":
        assert d == pytest.approx(d_lin, abs=1e-4)
        assert np.max(np.abs(res.X - X_lin)) < 1e-4
    else:
        assert d == pytest.approx(margin if where == "margin" else soft, abs=1e-9)


def test_a_start_the_initial_penalty_does_not_pull_to_feasibility_ends_feasible():
    """A tiny μ first: the penalty grows tenfold until the constraints hold."""
    margin = 0.01
    prob, *_ = wall_problem()
    X0 = prob.path.straight()
    ev0 = prob.evaluate(X0)
    assert ev0.prox.distance[0] < 0.0 and abs(ev0.r_att[0]) > 0.05
    mu0 = 1e-4
    res = solve_sqp(prob, X0, SQPOptions(margin_m=margin, penalty=mu0))
    assert res.feasible
    assert res.penalty >= 10 * mu0  # continuation, not the first μ, got there
    assert res.evaluation.prox.distance[0] >= margin - 1e-9
    assert abs(res.evaluation.r_att[0]) < 1e-6


def test_contradictory_clearance_rows_end_infeasible_at_the_least_violation():
    """θ₂(½) ≥ 0.2 and θ₂(½) ≤ 0.1: feasible False, finite X, the ℓ1 shortfall at its minimum."""
    s = U.size // 2
    up, down = sample_row(np.array([0.0, 1.0]), s), sample_row(np.array([0.0, -1.0]), s)
    margin = 0.01
    clear = (np.array([s, s]), np.array([0, 1]), affine([up, down], [0.2, -0.1]))
    att = path_mean_row(C_ATT)
    prob = PathProblem(affine([att], [att[1] + 0.1]), clear=clear, n_pairs=2)
    res = solve_sqp(prob, prob.path.straight(), SQPOptions(margin_m=margin))
    assert not res.feasible
    assert np.all(np.isfinite(res.X))
    assert res.iterations <= SQPOptions.max_iterations
    shortfall = np.maximum(0.0, margin - res.evaluation.prox.distance).sum()
    # any θ₂(½) between the walls falls short by their gap plus both margins, and no less
    assert shortfall == pytest.approx(0.1 + 2 * margin, abs=1e-9)
    assert abs(res.evaluation.r_att[0]) < 1e-6  # the satisfiable equality still holds


def test_an_equality_beyond_the_joint_limits_ends_infeasible_at_the_limits():
    """c·mean θ = 5 with |θ| ≤ 1: every free control point ends at its limit, none past it."""
    row = path_mean_row(C_ATT)
    limit, inset = 1.0, SQPOptions.limit_margin_rad
    prob = PathProblem(affine([row], [5.0]), limit=limit)
    res = solve_sqp(prob, prob.path.straight())
    assert not res.feasible and np.all(np.isfinite(res.X))
    # the best the box allows: θ₁'s control points at the top, θ₂'s at the bottom
    best = np.zeros_like(res.X)
    best[:-1] = [limit - inset, -(limit - inset)]
    assert np.max(np.abs(res.X - best)) < 1e-9
    r_best = row[0] @ best.reshape(-1) + row[1] - 5.0
    assert res.evaluation.r_att[0] == pytest.approx(r_best, abs=1e-9)


def two_link_tip(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tip (2,) of a planar arm of two unit links at joints q, and its Jacobian (2, 2)."""
    a, b = q[0], q[0] + q[1]
    p = np.array([np.cos(a) + np.cos(b), np.sin(a) + np.sin(b)])
    J = np.array([[-np.sin(a) - np.sin(b), -np.sin(b)], [np.cos(a) + np.cos(b), np.cos(b)]])
    return p, J


def curved_problem(tip_goal: bool) -> PathProblem:
    """A curved "attitude": a two-link arm's tip height at the path's mean joints.

    With ``tip_goal``, also the tip's x at the goal, a row on the free goal shift.
    """
    rows = [path_mean_row(c) for c in np.eye(2)]  # σ = mean_u θ(u) = J·vec(X) + constant
    J_mean = np.array([r[0] for r in rows])
    c_mean = np.array([r[1] for r in rows])
    y_goal = 1.41  # the straight path's mean joints reach 1.16
    x_goal = two_link_tip(GOAL)[0][0] - 0.08

    def att(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p, Jq = two_link_tip(J_mean @ X.reshape(-1) + c_mean)
        return np.array([p[1] - y_goal]), (Jq[1] @ J_mean)[None]

    def ee(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p, Jq = two_link_tip(GOAL + X[-1])
        J = np.zeros((1, *X.shape))
        J[0, -1] = Jq[0]
        return np.array([p[0] - x_goal]), J.reshape(1, -1)

    return PathProblem(att, ee if tip_goal else None, free_goal=tip_goal)


def residual(ev: Point) -> float:
    return max(float(np.max(np.abs(ev.r_att))), float(np.max(np.abs(ev.r_ee), initial=0.0)))


def test_a_curved_equality_converges_quadratically_to_its_tolerance():
    """Each QP is Newton's step for the residual: r_k+1 ≤ r_k², from 0.25 to 1e-8 in 3 QPs."""
    prob = curved_problem(tip_goal=False)
    X0 = prob.path.straight()
    r0 = residual(prob.evaluate(X0))
    assert r0 > 0.2
    seen: list[float] = []
    res = solve_sqp(prob, X0, callback=lambda it, ev, mu: seen.append(residual(ev)))
    assert res.feasible
    assert res.iterations <= 4 and len(seen) == res.iterations  # every QP accepted
    assert res.attitude_residual_rad < 1e-7  # the last step overshoots the tolerance (1e-6)
    r = [r0, *seen]
    # quadratic with a constant below 1 (the curvature of the tip height is at most 2)
    assert all(b <= a**2 for a, b in zip(r[1:], r[2:], strict=False))
    assert all(b < 0.1 * a for a, b in zip(r, r[1:], strict=False))


def projected(prob: PathProblem, X: np.ndarray) -> np.ndarray:
    """X moved onto the equalities by minimum-norm Gauss–Newton steps (to 1e-14).

    A fixed goal shift (the last row) stays where it is.
    """
    fixed = np.zeros(X.shape, dtype=bool)
    fixed[-1] = not prob.free_goal
    for _ in range(20):
        ev = prob.evaluate(X)
        r = np.r_[ev.r_att, ev.r_ee]
        if np.max(np.abs(r)) < 1e-14:
            return X
        J = np.where(fixed.reshape(-1), 0.0, np.vstack([ev.J_att, ev.J_ee]))
        X = X - np.reshape(np.linalg.pinv(J) @ r, X.shape)
    raise AssertionError("the projection did not converge")


def test_a_curved_problem_ends_at_a_kkt_point_without_restoration():
    """Energy kept to the end, tight tolerances: the energy gradient in the rows' span.

    The QP holds the energy's Hessian, not the Lagrangian's, so optimality converges linearly
    (about 30× per step here); the point restoration stops at is a little off it.
    """
    prob = curved_problem(tip_goal=True)
    opts = SQPOptions(restoration=False, energy_rtol=1e-12, tol_att_rad=1e-11, tol_ee=1e-11)
    res = solve_sqp(prob, prob.path.straight(), opts)
    first = solve_sqp(prob, prob.path.straight())

    def stationarity(X: np.ndarray, ev: Point) -> float:
        N = null_space(np.vstack([ev.J_att, ev.J_ee]))
        g = energy_gradient(prob.path, X)
        return float(np.linalg.norm(N.T @ g) / np.linalg.norm(g))

    assert res.feasible and first.feasible
    assert res.iterations <= 10
    assert res.attitude_residual_rad < 1e-11 and res.ee_residual < 1e-11
    assert stationarity(res.X, res.evaluation) < 1e-5
    assert stationarity(first.X, first.evaluation) > 1e-4  # restoration's point is not KKT
    assert np.any(res.X[-1] != 0.0)  # the free goal shift moved
    # a minimum, not a saddle: feasible neighbours along the constraints cost more energy
    N = null_space(np.vstack([res.evaluation.J_att, res.evaluation.J_ee]))
    E_star = energy(prob.path, res.X)
    for t in (N.T * 1e-2).tolist() + (N.T * -1e-2).tolist():
        X = projected(prob, res.X + np.reshape(t, res.X.shape))
        assert energy(prob.path, X) > E_star


def test_a_step_the_curvature_spoils_is_saved_by_the_second_order_correction():
    """The Maratos effect: 0.3 rad along a curved constraint from its optimum and 3e-4 rad off.

    The first QP's full step (to the trust radius) leaves more violation than it removes, by
    the constraint's curvature, so the merit rises; the corrected step is accepted instead.
    """
    prob = curved_problem(tip_goal=False)
    tight = SQPOptions(restoration=False, energy_rtol=1e-12, tol_att_rad=1e-11)
    X_opt = solve_sqp(prob, prob.path.straight(), tight).X
    J = prob.evaluate(X_opt).J_att[0].reshape(X_opt.shape)
    J[-1] = 0.0  # the goal shift is fixed
    along = np.zeros_like(X_opt)
    along[:-1, 0] = 1.0  # θ₁'s control points up, projected on the constraint's tangent
    along -= (np.sum(along * J) / np.sum(J * J)) * J
    X_on = projected(prob, X_opt + 0.3 * along / np.max(np.abs(along)))
    X0 = X_on + 1e-3 * J / np.linalg.norm(J)
    r0 = abs(prob.evaluate(X0).r_att[0])
    assert 1e-4 < r0 < 1e-3
    res = solve_sqp(prob, X0, SQPOptions(max_iterations=1))
    assert res.iterations == 1
    assert np.max(np.abs(res.X - X0)) > 0.25  # a full step was taken at the first QP
    assert res.attitude_residual_rad < r0
    assert energy(prob.path, res.X) < energy(prob.path, X0)


def test_the_sample_grid_is_refined_where_the_path_moves_too_far_between_samples():
    """max_sample_step_rad: the problem gets samples at most that step apart along the path."""
    row = path_mean_row(C_ATT)
    prob = PathProblem(affine([row], [row[1] + 0.3]))
    step = 0.02
    X0 = prob.path.straight()
    assert np.max(np.abs(np.diff(prob.evaluate(X0).theta, axis=0))) > 2 * step
    res = solve_sqp(prob, X0, SQPOptions(max_sample_step_rad=step))
    assert res.feasible
    assert set(U.tolist()) <= set(prob.u.tolist()) and prob.u.size > U.size
    assert np.max(np.abs(np.diff(res.evaluation.theta, axis=0))) <= step


@pytest.mark.parametrize("tip_goal", [False, True])
def test_the_second_order_correction_is_the_minimum_energy_norm_newton_step(tip_goal):
    """δ = −H⁻¹Jᵀ(JH⁻¹Jᵀ)⁻¹r: J·δ = −r, Hδ in the rows' span, nothing on a fixed goal shift."""
    prob = curved_problem(tip_goal)
    merit = Merit(prob, 0.0)
    metric = qp_metric(prob, merit, SQPOptions.limit_margin_rad)
    ev = prob.evaluate(prob.path.straight())
    lin = linearise(prob, ev, SQPOptions.max_rows_per_pair)
    delta = _second_order_correction(ev, lin, metric)
    assert delta is not None
    J = np.vstack([lin.J_att, lin.J_ee])
    r = np.r_[ev.r_att, ev.r_ee]
    assert np.max(np.abs(J @ delta + r)) < 1e-14 and np.max(np.abs(r)) > 0.2
    free = metric.free_idx
    assert np.all(delta[np.setdiff1d(np.arange(delta.size), free)] == 0.0)
    H = 2.0 * np.kron(merit.Q, np.eye(2))[np.ix_(free, free)]
    N = null_space(J[:, free])  # any other solution adds a null-space move, and costs more
    assert np.linalg.norm(N.T @ (H @ delta[free])) < 1e-12 * np.linalg.norm(H @ delta[free])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_newton_step_is_the_least_energy_solution_of_the_linearised_equalities(seed):
    """min_norm_step (polish, second-order correction) against the KKT system of
    min ½δᵀHδ s.t. Jδ = −r, with H as a solve and as a kept inverse; fixed variables stay 0."""
    rng = np.random.default_rng(seed)
    K, n, m = 6, 3, 4
    free = free_variables(K, n, free_goal=bool(seed % 2))
    Q = rng.normal(size=(K, K))
    H = energy_hessian(Q @ Q.T + K * np.eye(K), n, free)
    J = rng.normal(size=(m, free.size))
    r = rng.normal(size=m)
    kkt = np.block([[H, J.T], [J, np.zeros((m, m))]])
    expected = np.linalg.solve(kkt, np.r_[np.zeros(free.size), -r])[: free.size]
    for HiJt in (np.linalg.solve(H, J.T), np.linalg.inv(H) @ J.T):
        delta = min_norm_step(HiJt, J, r, free, K * n)
        np.testing.assert_allclose(delta[free], expected, rtol=1e-10, atol=1e-12)
        assert np.max(np.abs(J @ delta[free] + r)) < 1e-12
        assert np.all(np.delete(delta, free) == 0.0)
        assert free.size == (K if seed % 2 else K - 1) * n
    J0 = np.vstack([J[0], np.zeros(free.size)])  # a row that moves nothing: no step
    with pytest.raises(np.linalg.LinAlgError):
        min_norm_step(np.linalg.solve(H, J0.T), J0, r[:2], free, K * n)


def test_the_rows_kept_are_the_closest_local_minima_of_each_pair_and_their_neighbours():
    """Pair 0 along 12 samples has minima at 2, 5, 9: the closest two (max_rows 6) and ± 1 stay."""
    d0 = np.array([5, 4, 1, 4, 3, 2, 3, 6, 6, 0.5, 2, 4], dtype=float)
    # pair 1: samples 0, 2, 4 are not adjacent, so each is a minimum of its own; the closest
    # two, 4 and 2, keep the pair's rows next to them (sample 0 too)
    d1 = np.array([3.0, 2.0, 1.0])
    sample = np.r_[np.arange(12), [0, 2, 4]]
    pair = np.r_[np.zeros(12, int), np.ones(3, int)]
    order = np.random.default_rng(0).permutation(sample.size)  # rows in any order
    rows = Rows(sample[order], pair[order], np.r_[d0, d1][order], np.zeros(12))
    kept = select_rows(SimpleNamespace(prox=rows), max_rows=6)
    got = {(int(rows.pair[k]), int(rows.sample[k])) for k in kept}
    assert got == {(0, 1), (0, 2), (0, 3), (0, 8), (0, 9), (0, 10), (1, 0), (1, 2),
                   (1, 4)}
    assert kept.size == len(got)


@pytest.mark.parametrize("radius", [0.3, 0.05, 0.01])
def test_a_smaller_trust_region_at_the_same_point_reuses_the_qp_and_gives_a_fresh_solves_step(
        radius):
    """The trust-region loop shrinks ρ at one point: the reused QP (DAQP's setup kept, the
    bounds updated) gives the step a QP set up from scratch gives, and its model drop."""
    prob, _, _, _ = wall_problem()
    merit = Merit(prob, 0.01)
    merit.margin = np.full(1, 0.01)
    metric = qp_metric(prob, merit, 1e-3)
    ev = prob.evaluate(prob.path.straight())
    lin = linearise(prob, ev, 12)
    reuse = QPReuse()
    first, _ = qp_step(merit, ev, lin, metric, prob, QPWeights(100.0, 1.0), reuse)
    assert first is not None and reuse.holds(ev, lin, metric, 100.0, 1.0)
    kept = reuse.model
    step, drop = qp_step(merit, ev, lin, metric, prob, QPWeights(100.0, radius), reuse)
    fresh, fresh_drop = qp_step(merit, ev, lin, metric, prob, QPWeights(100.0, radius))
    assert reuse.model is kept  # updated, not set up again
    assert step is not None and fresh is not None
    assert np.max(np.abs(step)) <= radius + 1e-9  # the smaller box holds
    np.testing.assert_allclose(step, fresh, atol=1e-7)
    assert drop == pytest.approx(fresh_drop, rel=1e-6, abs=1e-9)
    # another μ is another QP: set up anew
    qp_step(merit, ev, lin, metric, prob, QPWeights(1000.0, radius), reuse)
    assert reuse.model is not kept
