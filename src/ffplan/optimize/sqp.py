"""Sequential convex programming with an exact penalty and a trust region (as TrajOpt does).

At each iterate the path energy is kept exactly (it is quadratic in X) and the constraints are
linearised: the attitude and end-effector equalities and the clearance inequalities enter an
ℓ1 penalty through slack variables, so every subproblem is a feasible QP whatever the
linearisation says; joint limits and the trust region ‖ΔX‖∞ ≤ ρ are box constraints. The QP is
solved by DAQP, a dual active-set solver for small dense QPs: ~100 variables and ~50 rows, an
exact active set (no ADMM tolerance to tune), native simple bounds, about 1 ms per solve.
(proxsuite 0.8.0's dense ProxQP reported these elastic QPs, which are feasible by
construction, as primal infeasible; DAQP and PIQP solve them.)

A step is accepted when the true merit (energy + μ·violation, evaluated by integrating the
attitude and calling coal) falls by at least a quarter of what the model predicted; ρ grows
after good steps and shrinks after bad ones. When the iterates stop improving with constraints
still violated, μ grows tenfold (penalty continuation); the solve ends when every constraint
holds to its tolerance. Violations are scaled (mrad, mm) so that one μ fits all of them.

Clearance rows: for every pair, the samples where its distance has a local minimum below the
activation distance, and their neighbours (the rows the trust region can make binding).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import daqp
import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.optimize.problem import Evaluation, SteerProblem

#: residual scales of the penalty: 1 mrad, 1 mm, 1 mm
ATT_SCALE_RAD, EE_SCALE, DIST_SCALE_M = 1e-3, 1e-3, 1e-3


@dataclass(frozen=True)
class SQPOptions:
    """Settings of :func:`solve_sqp`.

    Attributes:
        margin_m: clearance the clearance rows aim at (m), from obstacles and between bodies.
        accept_margin_m: clearance that counts as met at the samples (m; default margin_m):
            a little less than the aim, so that the solve ends once it is safely clear.
        max_iterations: QP solves in all.
        trust_radius_rad: initial trust region (∞-norm of the control-point step, rad).
        min_trust_radius_rad: the solve stops when the trust region shrinks below this.
        penalty: initial penalty weight μ (per mrad / mm of violation).
        max_penalty: largest μ.
        tol_att_rad: attitude residual that counts as met on the sample grid (rad); the
            polish on the output samples takes it the rest of the way.
        energy_rtol: the solve ends once the constraints are met and an accepted step lowers
            the path energy by less than this fraction.
        restore_att_rad: below this attitude residual (clearance met), steps only cancel the
            violations (restoration), and the solve ends as soon as they are met.
        max_sample_step_rad: when the path grows so that a joint moves more than this between
            two constraint samples, the uniform sample grid is made finer (up to
            ``max_samples``), so that no link passes through an obstacle between samples
            (0: off; the output samples are checked after the solve in any case).
        tol_ee: end-effector residual that counts as met (m, rad); the polish on the output
            samples takes both residuals to ~1e-12.
        limit_margin_rad: control points stay this far inside the joint limits (rad).
        max_rows_per_pair: clearance rows per pair (the closest minima first).
        time_limit_s: wall-time budget of one solve (s).
    """

    margin_m: float = 0.005
    accept_margin_m: float | None = None
    max_iterations: int = 80
    trust_radius_rad: float = 0.3
    min_trust_radius_rad: float = 1e-6
    penalty: float = 100.0
    max_penalty: float = 1e6
    tol_att_rad: float = 1e-6
    energy_rtol: float = 1e-3
    restore_att_rad: float = 2e-5
    max_sample_step_rad: float = 0.0
    max_samples: int = 481
    tol_ee: float = 1e-6
    limit_margin_rad: float = 1e-3
    max_rows_per_pair: int = 12
    time_limit_s: float = 60.0


@dataclass(frozen=True)
class SQPResult:
    """Outcome of :func:`solve_sqp`.

    Attributes:
        X: the last accepted variables.
        evaluation: the problem evaluated at X.
        feasible: every constraint holds to its tolerance (clearance ≥ margin at the samples).
        iterations: QP solves.
        penalty: the final μ.
        attitude_residual_rad, ee_residual, min_clearance_m: what is left at X.
        time_s: wall time (s).
    """

    X: FloatArray
    evaluation: Evaluation
    feasible: bool
    iterations: int
    penalty: float
    attitude_residual_rad: float
    ee_residual: float
    min_clearance_m: float
    time_s: float


IterationCallback = Callable[[int, Evaluation, float], None]


class _Merit:
    """Energy + μ·(scaled violations) of an evaluation, and the pieces it is made of."""

    def __init__(self, problem: SteerProblem, opts: SQPOptions) -> None:
        self.p, self.o = problem, opts
        self.Q, self.B = problem.path.energy_matrices()
        self.margin_m = opts.margin_m  # the clearance the penalty measures against

    def energy(self, X: FloatArray) -> float:
        return float(np.sum(X * (self.Q @ X)) + 2.0 * np.sum(self.B * X))

    def energy_gradient(self, X: FloatArray) -> FloatArray:
        return 2.0 * (self.Q @ X + self.B)

    def violation(self, ev: Evaluation) -> float:
        v = np.sum(np.abs(ev.r_att)) / ATT_SCALE_RAD + np.sum(np.abs(ev.r_ee)) / EE_SCALE
        return float(v + self.clearance_violation(ev))

    def clearance_violation(self, ev: Evaluation) -> float:
        prox = ev.prox
        if not prox.distance.size:
            return 0.0
        short = np.maximum(0.0, self.margin_m - prox.distance)
        worst = np.zeros(self.p.clearance.n_pairs if self.p.clearance else 0)
        np.maximum.at(worst, prox.pair, short)
        return float(worst.sum() / DIST_SCALE_M)

    def __call__(self, ev: Evaluation, mu: float, w: float = 1.0) -> float:
        return w * self.energy(ev.X) + mu * self.violation(ev)


def _select_rows(ev: Evaluation, max_rows: int) -> IntArray:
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


def solve_sqp(problem: SteerProblem, X0: FloatArray, opts: SQPOptions | None = None,
              callback: IterationCallback | None = None) -> SQPResult:
    """Minimise the path energy subject to the steering constraints, from X0.

    Args:
        problem: constraints and samples.
        X0: initial variables (K, n) (the seed path).
        opts: settings.
        callback: called after every accepted step with (iteration, evaluation, μ).
    """
    t0 = time.perf_counter()
    o = opts or SQPOptions()
    p = problem
    merit = _Merit(p, o)
    K, n = p.path.K, p.chaser.n_joints
    nx = K * n
    lo = np.asarray(p.chaser.lower_limits + o.limit_margin_rad, dtype=float)
    hi = np.asarray(p.chaser.upper_limits - o.limit_margin_rad, dtype=float)
    free = np.ones((K, n), dtype=bool)
    if not p.free_goal:
        free[-1] = False
    free_idx = np.flatnonzero(free.reshape(-1))
    H_full = 2.0 * np.kron(merit.Q, np.eye(n))
    H_x = np.asarray(H_full[np.ix_(free_idx, free_idx)], dtype=np.float64)
    # constant: the second-order corrections reuse it
    H_inv = np.asarray(np.linalg.inv(H_x), dtype=np.float64)

    X = np.array(X0, dtype=float)
    if p.clearance is not None:
        p.clearance.reset()  # every pair at the first evaluation
    ev = p.evaluate(X)
    mu = o.penalty
    rho = o.trust_radius_rad
    it = 0

    accept = o.margin_m if o.accept_margin_m is None else o.accept_margin_m

    def ok(e: Evaluation) -> bool:
        dist_ok = (not e.prox.distance.size) or bool(e.prox.distance.min() >= accept - 1e-9)
        ee_ok = (not e.r_ee.size) or float(np.max(np.abs(e.r_ee))) <= o.tol_ee
        return bool(np.max(np.abs(e.r_att)) <= o.tol_att_rad and ee_ok and dist_ok)

    def restoring(e: Evaluation) -> bool:
        dist_ok = (not e.prox.distance.size) or bool(e.prox.distance.min() >= accept - 1e-9)
        ee_ok = (not e.r_ee.size) or float(np.max(np.abs(e.r_ee))) <= 10.0 * o.tol_ee
        return bool(np.max(np.abs(e.r_att)) <= o.restore_att_rad and ee_ok and dist_ok)

    last_drop = np.inf
    while it < o.max_iterations and time.perf_counter() - t0 < o.time_limit_s:
        if ok(ev) and (last_drop < o.energy_rtol or restoring(ev)):
            break
        # near feasibility, restoration: steps that only cancel the violations (minimum norm in
        # the energy's metric), so that the last digits converge like Newton's method instead
        # of trading energy against curvature the QP does not see
        if o.max_sample_step_rad > 0 and _refine_grid(p, ev, o):
            ev = p.evaluate(X)
        # (in restoration the clearance only has to stay above the accepted margin: measured
        # against the aim, GJK's last digits would be noise in the merit)
        w = 0.0 if restoring(ev) else 1.0
        merit.margin_m = accept - 1e-9 if w == 0.0 else o.margin_m
        J_att, J_ee, J_d = p.linearise(ev)
        rows = _select_rows(ev, o.max_rows_per_pair) if ev.prox.distance.size else np.zeros(0, int)
        J_d, d_rows = J_d[rows], ev.prox.distance[rows]
        pair_of_row = ev.prox.pair[rows]
        pairs, pair_index = np.unique(pair_of_row, return_inverse=True)
        improved = False
        while it < o.max_iterations and rho >= o.min_trust_radius_rad:
            it += 1
            step, model_drop = _qp_step(merit, ev, mu, rho, H_x, free_idx, nx, lo, hi, p,
                                        J_att, J_ee, J_d, d_rows, pair_index, pairs.size, o, w)
            if step is None:
                rho *= 0.5
                continue
            if model_drop <= 1e-12 * max(1.0, abs(merit(ev, mu, w))):
                break  # the model sees no progress at this μ
            X_new = X + step.reshape(K, n)
            ev_new = p.evaluate(X_new)
            ratio = (merit(ev, mu, w) - merit(ev_new, mu, w)) / model_drop
            if ratio <= 0.25:
                # second-order correction (Maratos effect): cancel the equality residuals
                # left at the trial point by a minimum-norm step in the energy's metric
                soc = _second_order_correction(ev_new, J_att, J_ee, H_inv, free_idx, nx)
                if soc is not None:
                    X_soc = X_new + soc.reshape(K, n)
                    X_soc[:-1] = np.clip(X_soc[:-1], lo, hi)  # the correction keeps the limits
                    X_soc[-1] = np.clip(p.target.goal_joints + X_soc[-1], lo, hi) \
                        - p.target.goal_joints if p.free_goal else 0.0
                    soc = (X_soc - X_new).reshape(-1)
                    ev_soc = p.evaluate(X_soc)
                    ratio_soc = (merit(ev, mu, w) - merit(ev_soc, mu, w)) / model_drop
                    if ratio_soc > ratio:
                        step, X_new, ev_new, ratio = step + soc, ev_soc.X, ev_soc, ratio_soc
            if ratio > 0.25:
                e_old = merit.energy(X)
                X, ev = X_new, ev_new
                last_drop = (e_old - merit.energy(X)) / max(abs(e_old), 1e-12)
                if ratio > 0.75 and np.max(np.abs(step)) > 0.9 * rho:
                    rho = min(2.0 * rho, 1.0)
                improved = True
                if callback is not None:
                    callback(it, ev, mu)
                break
            rho *= 0.25 if ratio < 0.0 else 0.5
        if improved:
            continue
        last_drop = 0.0  # no step improves the merit: done if feasible
        if ok(ev) or mu >= o.max_penalty:
            break
        mu *= 10.0
        rho = max(rho, 1e-3)
    dmin = float(ev.prox.min_per_sample.min()) if ev.prox.min_per_sample.size else np.inf
    return SQPResult(X, ev, ok(ev), it, mu, float(np.linalg.norm(ev.r_att)),
                     float(np.linalg.norm(ev.r_ee)) if ev.r_ee.size else 0.0, dmin,
                     time.perf_counter() - t0)


def _refine_grid(p: SteerProblem, ev: Evaluation, o: SQPOptions) -> bool:
    """Add uniform samples where the joints move more than allowed between samples."""
    step = float(np.max(np.abs(np.diff(ev.theta, axis=0))))
    if step <= o.max_sample_step_rad or p.u.size >= o.max_samples:
        return False
    rate = step * (p.u.size - 1)
    n = int(min(o.max_samples, np.ceil(2.0 * rate / o.max_sample_step_rad) + 1))
    p.set_samples(np.unique(np.concatenate([p.u, np.linspace(0.0, 1.0, n)])))
    return True


def _second_order_correction(ev: Evaluation, J_att: FloatArray, J_ee: FloatArray,
                             H_inv: FloatArray, free_idx: IntArray, nx: int
                             ) -> FloatArray | None:
    """δ = −H⁻¹Jᵀ(JH⁻¹Jᵀ)⁻¹·r at a trial point: its equality residuals r to first order."""
    J = np.vstack([J_att, J_ee])[:, free_idx]
    r = np.concatenate([ev.r_att, ev.r_ee])
    if not r.size:
        return None
    HiJt = H_inv @ J.T
    try:
        lam = np.linalg.solve(J @ HiJt, r)
    except np.linalg.LinAlgError:
        return None
    out = np.zeros(nx)
    out[free_idx] = -HiJt @ lam
    return out


def _qp_step(merit: _Merit, ev: Evaluation, mu: float, rho: float, H_x: FloatArray,
             free_idx: IntArray, nx: int, lo: FloatArray, hi: FloatArray,
             p: SteerProblem, J_att: FloatArray, J_ee: FloatArray, J_d: FloatArray,
             d_rows: FloatArray, pair_index: IntArray, n_pairs: int, o: SQPOptions,
             w: float = 1.0) -> tuple[FloatArray | None, float]:
    """One trust-region QP: the step (flattened K·n) and the drop of the model merit.

    ``w`` weighs the energy in the merit (0: restoration, the energy is only the metric).
    """
    nf = free_idx.size
    da, de = J_att.shape[0], J_ee.shape[0]
    ns = da + de + n_pairs  # slacks: |r_att|, |r_ee| per component, one per close pair
    nz = nf + ns
    H = np.zeros((nz, nz))
    H[:nf, :nf] = H_x
    H[nf:, nf:] = 1e-8 * np.eye(ns)  # DAQP needs H ≻ 0; slacks are in mrad / mm
    g = np.zeros(nz)
    g[:nf] = w * merit.energy_gradient(ev.X).reshape(-1)[free_idx]
    scale = np.r_[np.full(da, ATT_SCALE_RAD), np.full(de, EE_SCALE), np.full(n_pairs,
                                                                              DIST_SCALE_M)]
    g[nf:] = mu  # slacks in units of their scales (mrad, mm)
    Ja, Je, Jd = J_att[:, free_idx], J_ee[:, free_idx], J_d[:, free_idx]
    m_in = 2 * da + 2 * de + Jd.shape[0]
    C = np.zeros((m_in, nz))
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
        C[r + np.arange(k), nf + da + de + pair_index] = -DIST_SCALE_M
        u[r : r + k] = d_rows - merit.margin_m
        r += k
    # boxes: the trust region, the joint limits on the control points, slacks ≥ 0
    P = p.path.control_points(ev.X)
    X_now = ev.X
    goal_now = p.target.goal_joints + X_now[-1]
    box_lo_full = np.vstack([lo - X_now[:-1], (lo - goal_now)[None]]).reshape(-1)
    box_hi_full = np.vstack([hi - X_now[:-1], (hi - goal_now)[None]]).reshape(-1)
    del P
    lb = np.r_[np.maximum(-rho, np.minimum(box_lo_full[free_idx], 0.0)), np.zeros(ns)]
    ub = np.r_[np.minimum(rho, np.maximum(box_hi_full[free_idx], 0.0)), np.full(ns, 1e6)]
    # DAQP: the first nz bounds are simple bounds on z, the rest bound the rows of C
    sense = np.zeros(nz + m_in, dtype=np.int32)
    z, _, exitflag, _ = daqp.solve(H, g, C, np.r_[ub, u], np.r_[lb, np.full(m_in, -1e30)],
                                   sense)
    if exitflag < 1:
        return None, 0.0
    z = np.asarray(z)
    dx = np.zeros(nx)
    dx[free_idx] = z[:nf]
    # model merit drop: energy (exact quadratic) and the linearised violations
    e_grad = merit.energy_gradient(ev.X).reshape(-1)[free_idx]
    lin_e = w * float(e_grad @ z[:nf] + 0.5 * z[:nf] @ H_x @ z[:nf])
    viol_now = merit.violation(ev)
    viol_lin = (np.sum(np.abs(ev.r_att + Ja @ z[:nf])) / ATT_SCALE_RAD
                + (np.sum(np.abs(ev.r_ee + Je @ z[:nf])) / EE_SCALE if de else 0.0))
    if Jd.shape[0]:
        short = np.maximum(0.0, merit.margin_m - (d_rows + Jd @ z[:nf]))
        worst = np.zeros(n_pairs)
        np.maximum.at(worst, pair_index, short)
        viol_lin += float(worst.sum() / DIST_SCALE_M)
    return dx, float(-lin_e + mu * (viol_now - viol_lin))
