"""The subproblem of the SQP: the exact-penalty merit and its trust-region QP.

At each iterate the path energy is kept exactly (it is quadratic in X) and the constraints are
linearised (:func:`linearise`): the attitude and end-effector equalities and the clearance
inequalities enter an ℓ1 penalty through slack variables, so every subproblem is a feasible QP
whatever the linearisation says; joint limits and the trust region ‖ΔX‖∞ ≤ ρ are box
constraints. The QP is solved by DAQP, a dual active-set solver for small dense QPs: ~100
variables and ~50 rows, an exact active set (no ADMM tolerance to tune), native simple bounds,
about 1 ms per solve. (proxsuite 0.8.0's dense ProxQP reported these elastic QPs, which are
feasible by construction, as primal infeasible; DAQP and PIQP solve them.)

Violations are scaled (mrad, mm) so that one penalty weight μ fits all of them. Clearance rows:
for every pair, the samples where its distance has a local minimum below the activation
distance, and their neighbours (the rows the trust region can make binding).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import daqp
import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.optimize.sqp_problem import EvaluationT, SQPEvaluation, SQPModel, SQPProblem
from ffplan.trajectory.arrival_newton import energy_hessian, free_variables

#: residual scales of the penalty: 1 mrad, 1 mm, 1 mm
ATT_SCALE_RAD, EE_SCALE, DIST_SCALE_M = 1e-3, 1e-3, 1e-3


class Merit:
    """Energy + μ·(scaled violations) of an evaluation, and the pieces it is made of.

    Args:
        problem: the problem (its energy and pairs).
        margin_m: the clearance the penalty measures against, per pair (P,) or one for all
            (m; the solve may change it).
    """

    def __init__(self, problem: SQPModel, margin_m: FloatArray | float) -> None:
        self.p = problem
        self.Q, self.B = problem.path.energy_matrices()
        self.margin = per_pair(problem, margin_m)
        #: the soft clearance per pair (m; 0: none) and its weight per mm of shortfall
        self.soft = np.zeros_like(self.margin)
        self.soft_weight = 0.0

    def energy(self, X: FloatArray) -> float:
        """The path energy of variables X (up to a constant)."""
        return float(np.sum(X * (self.Q @ X)) + 2.0 * np.sum(self.B * X))

    def energy_gradient(self, X: FloatArray) -> FloatArray:
        """Gradient (K, n) of the energy."""
        return 2.0 * (self.Q @ X + self.B)

    def objective(self, ev: SQPEvaluation) -> float:
        """What the solve minimises: the energy plus the weighted soft-clearance shortfall."""
        return self.energy(ev.X) + self.soft_weight * self.soft_shortfall(ev)

    def soft_shortfall(self, ev: SQPEvaluation) -> float:
        """Sum over the pairs of their largest shortfall below the soft clearance (mm)."""
        prox = ev.prox
        if not self.soft_weight or not prox.distance.size:
            return 0.0
        short = np.maximum(0.0, self.soft[prox.pair] - prox.distance)
        worst = np.zeros(self.soft.size)
        np.maximum.at(worst, prox.pair, short)
        return float(worst.sum() / DIST_SCALE_M)

    def violation(self, ev: SQPEvaluation) -> float:
        """Scaled ℓ1 violation of the equalities plus the clearance shortfall."""
        v = np.sum(np.abs(ev.r_att)) / ATT_SCALE_RAD + np.sum(np.abs(ev.r_ee)) / EE_SCALE
        return float(v + self.clearance_violation(ev))

    def clearance_violation(self, ev: SQPEvaluation) -> float:
        """Sum over the pairs of their largest shortfall below the margin, scaled."""
        prox = ev.prox
        if not prox.distance.size:
            return 0.0
        short = np.maximum(0.0, self.margin[prox.pair] - prox.distance)
        worst = np.zeros(self.p.clearance.n_pairs if self.p.clearance else 0)
        np.maximum.at(worst, prox.pair, short)
        return float(worst.sum() / DIST_SCALE_M)

    def __call__(self, ev: SQPEvaluation, mu: float, w: float = 1.0) -> float:
        """The merit: w·(energy + soft shortfall) + μ·violation."""
        return w * self.objective(ev) + mu * self.violation(ev)


@dataclass(frozen=True)
class Linearised:
    """The constraints linearised at an iterate (Jacobians over all K·n variables).

    Attributes:
        J_att, J_ee: (d, K·n) attitude and (e, K·n) end-effector rows.
        J_d: (m, K·n) the kept clearance rows; d_rows: (m,) their distances (m).
        pair_index: (m,) each row's index among the kept pairs; n_pairs: their number.
        pair: (m,) each row's pair (index into the scene's pairs).
    """

    J_att: FloatArray
    J_ee: FloatArray
    J_d: FloatArray
    d_rows: FloatArray
    pair_index: IntArray
    n_pairs: int
    pair: IntArray


@dataclass(frozen=True)
class QPMetric:
    """What every QP of one solve shares: the energy Hessian on the free variables, limits.

    Attributes:
        H_x: Hessian of the energy on the free variables; H_inv: its inverse.
        free_idx: the free variables among the K·n (the goal shift is fixed for joint goals).
        nx: K·n.
        lo, hi: (n,) limits of the control points (rad).
    """

    H_x: FloatArray
    H_inv: FloatArray
    free_idx: IntArray
    nx: int
    lo: FloatArray
    hi: FloatArray


def per_pair(p: SQPModel, margin_m: FloatArray | float) -> FloatArray:
    """A clearance per pair of the problem's scene (m) from one value or one per pair."""
    n = p.clearance.n_pairs if p.clearance is not None else 0
    return np.array(np.broadcast_to(np.asarray(margin_m, dtype=float), (n,)))


def qp_metric(p: SQPModel, merit: Merit, limit_margin_rad: float) -> QPMetric:
    """The :class:`QPMetric` of a problem, the control points ``limit_margin_rad`` inside."""
    K, n = p.path.K, p.path.n_joints
    lo = np.asarray(p.lower_limits + limit_margin_rad, dtype=float)
    hi = np.asarray(p.upper_limits - limit_margin_rad, dtype=float)
    free_idx = free_variables(K, n, p.free_goal)
    H_x = np.asarray(2.0 * energy_hessian(merit.Q, n, free_idx), dtype=np.float64)
    # constant: the second-order corrections reuse it
    H_inv = np.asarray(np.linalg.inv(H_x), dtype=np.float64)
    return QPMetric(H_x, H_inv, free_idx, K * n, lo, hi)


def linearise(p: SQPProblem[EvaluationT], ev: EvaluationT, max_rows_per_pair: int
              ) -> Linearised:
    """The problem's Jacobians at ev, with the clearance rows of :func:`select_rows`."""
    rows = select_rows(ev, max_rows_per_pair) if ev.prox.distance.size else np.zeros(0, int)
    J_att, J_ee, J_d = p.linearise(ev, rows)  # the gradients of the kept rows only
    d_rows = ev.prox.distance[rows]
    pair_of_row = ev.prox.pair[rows]
    pairs, pair_index = np.unique(pair_of_row, return_inverse=True)
    return Linearised(J_att, J_ee, J_d, d_rows, pair_index, pairs.size, pair_of_row)


def select_rows(ev: SQPEvaluation, max_rows: int) -> IntArray:
    """Indices of the clearance rows: local minima along the path per pair, and neighbours."""
    prox = ev.prox
    keep: list[int] = []
    for pair in np.unique(prox.pair):
        rows = np.flatnonzero(prox.pair == pair)
        rows = rows[np.argsort(prox.sample[rows])]
        d = prox.distance[rows]
        smp = prox.sample[rows]
        # a local minimum: no smaller neighbour among the adjacent samples of this pair
        left = np.r_[np.inf, d[:-1]]
        right = np.r_[d[1:], np.inf]
        left = np.where(np.r_[False, np.diff(smp) == 1], left, np.inf)
        right = np.where(np.r_[np.diff(smp) == 1, False], right, np.inf)
        minima = np.flatnonzero((d <= left) & (d <= right))
        minima = minima[np.argsort(d[minima])][: max(1, max_rows // 3)]
        chosen = set()
        for m in minima:
            for k in (m - 1, m, m + 1):
                if 0 <= k < rows.size:
                    chosen.add(int(rows[k]))
        keep.extend(sorted(chosen))
    return np.array(keep, dtype=int)


class QPReuse:
    """The last trust-region QP of a solve, set up in DAQP, for the next radius at one point.

    The trust-region loop shrinks ρ at the same point and linearisation: only the simple
    bounds of the QP change. DAQP's setup (the Cholesky factor of the dense Hessian and the
    constraints in its metric) is most of a large QP's time; its ``update`` of the bounds
    keeps the factor.
    """

    def __init__(self) -> None:
        self.of: tuple[Any, ...] = ()  # (evaluation, linearisation, metric, μ, w) set up
        self.model: Any = None
        self.u = np.zeros(0)

    def holds(self, ev: Any, lin: Any, metric: Any, mu: float, w: float) -> bool:
        """Whether the QP set up last is the one of these objects (by identity) and weights."""
        if not self.of:
            return False
        e, li, me, m, ww = self.of
        return e is ev and li is lin and me is metric and m == mu and ww == w


@dataclass(frozen=True)
class QPWeights:
    """One trust-region QP's slack penalty μ, trust radius ρ (rad) and energy weight w.

    ``w`` weighs the energy and the soft clearance in the merit (0: restoration, the energy
    is only the metric).
    """

    mu: float
    rho: float
    w: float = 1.0


def qp_step(merit: Merit, ev: SQPEvaluation, lin: Linearised, metric: QPMetric, p: SQPModel,
            weights: QPWeights, reuse: QPReuse | None = None
            ) -> tuple[FloatArray | None, float]:
    """One trust-region QP: the step (flattened K·n) and the drop of the model merit.

    ``reuse``: the solve's last QP; when it was set up at the same point, linearisation, μ
    and w, only its trust-region bounds are updated.
    """
    mu, rho, w = weights.mu, weights.rho, weights.w
    nf = metric.free_idx.size
    ns = lin.J_att.shape[0] + lin.J_ee.shape[0] + lin.n_pairs  # slacks
    soft_rows, soft_index, n_soft = _soft_rows(merit, lin, w)
    if reuse is not None and reuse.holds(ev, lin, metric, mu, w):
        lb, ub = _boxes(p, ev, metric, rho, ns + n_soft)
        reuse.model.update(bupper=np.r_[ub, reuse.u],
                           blower=np.r_[lb, np.full(reuse.u.size, -1e30)])
        return _step(reuse.model.solve(), merit, ev, lin, metric, mu, w)
    nz = nf + ns + n_soft
    H = np.zeros((nz, nz))
    H[:nf, :nf] = metric.H_x
    H[nf:, nf:] = 1e-8 * np.eye(ns + n_soft)  # DAQP needs H ≻ 0; slacks are in mrad / mm
    g = np.zeros(nz)
    g[:nf] = w * merit.energy_gradient(ev.X).reshape(-1)[metric.free_idx]
    g[nf : nf + ns] = mu  # slacks in units of their scales (mrad, mm)
    g[nf + ns :] = w * merit.soft_weight
    C, u = _penalty_rows(ev, lin, metric.free_idx, ns, merit.margin[lin.pair])
    C = np.hstack([C, np.zeros((C.shape[0], n_soft))])
    if n_soft:
        # soft − (d + gΔ) ≤ s_soft
        Cs = np.zeros((soft_rows.size, nz))
        Cs[:, :nf] = -lin.J_d[soft_rows][:, metric.free_idx]
        Cs[np.arange(soft_rows.size), nf + ns + soft_index] = -DIST_SCALE_M
        C = np.vstack([C, Cs])
        u = np.r_[u, lin.d_rows[soft_rows] - merit.soft[lin.pair[soft_rows]]]
    lb, ub = _boxes(p, ev, metric, rho, ns + n_soft)
    # DAQP: the first nz bounds are simple bounds on z, the rest bound the rows of C
    m_in = C.shape[0]
    sense = np.zeros(nz + m_in, dtype=np.int32)
    model = daqp.Model()
    model.setup(H, g, C, np.r_[ub, u], np.r_[lb, np.full(m_in, -1e30)], sense)
    if reuse is not None:
        reuse.of, reuse.model, reuse.u = (ev, lin, metric, mu, w), model, u
    return _step(model.solve(), merit, ev, lin, metric, mu, w)


def _step(solved: tuple[Any, ...], merit: Merit, ev: SQPEvaluation, lin: Linearised,
          metric: QPMetric, mu: float, w: float) -> tuple[FloatArray | None, float]:
    """(step, model drop) of DAQP's result, or (None, 0) when it failed."""
    z, _, exitflag, _ = solved
    if exitflag < 1:
        return None, 0.0
    nf = metric.free_idx.size
    z = np.asarray(z)
    dx = np.zeros(metric.nx)
    dx[metric.free_idx] = z[:nf]
    return dx, _model_drop(merit, ev, lin, metric, mu, z[:nf], w)


def _soft_rows(merit: Merit, lin: Linearised, w: float) -> tuple[IntArray, IntArray, int]:
    """(rows, their soft slack index, number of soft slacks) of the soft clearance."""
    if not (w and merit.soft_weight) or not lin.d_rows.size:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int), 0
    rows = np.flatnonzero(lin.d_rows < merit.soft[lin.pair])
    pairs, index = np.unique(lin.pair[rows], return_inverse=True)
    return rows, index, int(pairs.size)


def _penalty_rows(ev: SQPEvaluation, lin: Linearised, free_idx: IntArray, ns: int,
                  margin_m: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(C, u) of the rows C·z ≤ u: |r + JΔ| ≤ s per equality, margin − (d + gΔ) ≤ s_pair."""
    nf = free_idx.size
    da, de = lin.J_att.shape[0], lin.J_ee.shape[0]
    scale = np.r_[np.full(da, ATT_SCALE_RAD), np.full(de, EE_SCALE), np.full(lin.n_pairs,
                                                                              DIST_SCALE_M)]
    Ja, Je, Jd = lin.J_att[:, free_idx], lin.J_ee[:, free_idx], lin.J_d[:, free_idx]
    m_in = 2 * da + 2 * de + Jd.shape[0]
    C = np.zeros((m_in, nf + ns))
    u = np.zeros(m_in)
    r = 0
    for J, res, off in ((Ja, ev.r_att, nf), (Je, ev.r_ee, nf + da)):
        k = J.shape[0]
        if not k:
            continue
        # r + JΔ ≤ s and −(r + JΔ) ≤ s
        S = -np.diag(scale[off - nf : off - nf + k])
        C[r : r + k, :nf], C[r : r + k, off : off + k], u[r : r + k] = J, S, -res
        r += k
        C[r : r + k, :nf], C[r : r + k, off : off + k], u[r : r + k] = -J, S, res
        r += k
    if Jd.shape[0]:
        # m − (d + gΔ) ≤ s_pair
        k = Jd.shape[0]
        C[r : r + k, :nf] = -Jd
        C[r + np.arange(k), nf + da + de + lin.pair_index] = -DIST_SCALE_M
        u[r : r + k] = lin.d_rows - margin_m
    return C, u


def _boxes(p: SQPModel, ev: SQPEvaluation, metric: QPMetric, rho: float, ns: int
           ) -> tuple[FloatArray, FloatArray]:
    """(lb, ub) of z: the trust region, the joint limits on the control points, slacks ≥ 0."""
    lo, hi, free_idx = metric.lo, metric.hi, metric.free_idx
    X_now = ev.X
    goal_now = p.goal_joints + X_now[-1]
    box_lo_full = np.vstack([lo - X_now[:-1], (lo - goal_now)[None]]).reshape(-1)
    box_hi_full = np.vstack([hi - X_now[:-1], (hi - goal_now)[None]]).reshape(-1)
    lb = np.r_[np.maximum(-rho, np.minimum(box_lo_full[free_idx], 0.0)), np.zeros(ns)]
    ub = np.r_[np.minimum(rho, np.maximum(box_hi_full[free_idx], 0.0)), np.full(ns, 1e6)]
    return lb, ub


def _model_drop(merit: Merit, ev: SQPEvaluation, lin: Linearised, metric: QPMetric, mu: float,
                dz: FloatArray, w: float) -> float:
    """Drop of the model merit for the step dz (free variables).

    The energy is exact (quadratic), the violations are linearised.
    """
    free_idx = metric.free_idx
    Ja, Je, Jd = lin.J_att[:, free_idx], lin.J_ee[:, free_idx], lin.J_d[:, free_idx]
    e_grad = merit.energy_gradient(ev.X).reshape(-1)[free_idx]
    lin_e = w * float(e_grad @ dz + 0.5 * dz @ metric.H_x @ dz)
    viol_now = merit.violation(ev)
    viol_lin = (np.sum(np.abs(ev.r_att + Ja @ dz)) / ATT_SCALE_RAD
                + (np.sum(np.abs(ev.r_ee + Je @ dz)) / EE_SCALE if Je.shape[0] else 0.0))
    soft_drop = 0.0
    if Jd.shape[0]:
        d_lin = lin.d_rows + Jd @ dz
        viol_lin += _worst_per_pair(merit.margin[lin.pair] - d_lin, lin)
        if w and merit.soft_weight:
            soft_lin = _worst_per_pair(merit.soft[lin.pair] - d_lin, lin)
            soft_drop = w * merit.soft_weight * (merit.soft_shortfall(ev) - soft_lin)
    return float(-lin_e + soft_drop + mu * (viol_now - viol_lin))


def _worst_per_pair(short: FloatArray, lin: Linearised) -> float:
    """Sum over the kept pairs of their largest positive shortfall (scaled)."""
    worst = np.zeros(lin.n_pairs)
    np.maximum.at(worst, lin.pair_index, np.maximum(0.0, short))
    return float(worst.sum() / DIST_SCALE_M)
