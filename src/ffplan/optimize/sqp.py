"""Sequential convex programming with an exact penalty and a trust region (as TrajOpt does).

Each iteration solves the trust-region QP of :mod:`.subproblem`: the path energy exactly, the
constraints linearised inside an ℓ1 penalty (slacks), joint limits and the trust region as
boxes. A step is accepted when the true merit (energy + μ·violation, evaluated by integrating
the attitude and calling coal) falls by at least a quarter of what the model predicted; ρ grows
after good steps and shrinks after bad ones. A rejected step gets one second-order correction
(the Maratos effect). When the iterates stop improving with constraints still violated, μ grows
tenfold (penalty continuation); the solve ends when every constraint holds to its tolerance.
Near feasibility the steps only cancel the violations (restoration).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Generic

import numpy as np

from ffplan._types import FloatArray
from ffplan.optimize.sqp_problem import EvaluationT, SQPEvaluation, SQPModel, SQPProblem
from ffplan.optimize.subproblem import (
    Linearised,
    Merit,
    QPMetric,
    QPReuse,
    QPWeights,
    linearise,
    per_pair,
    qp_metric,
    qp_step,
)
from ffplan.trajectory.arrival_newton import min_norm_step


@dataclass(frozen=True)
class SQPOptions:
    """Settings of :func:`solve_sqp`.

    Attributes:
        margin_m: clearance the clearance rows aim at (m): one for every pair, or one per pair
            of the scene (P,) (obstacle pairs and self pairs have their own).
        accept_margin_m: clearance that counts as met at the samples (m, one or per pair;
            default margin_m): a little less than the aim, so that the solve ends once it is
            safely clear.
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
        soft_m: the soft clearance per pair (m, one or per pair; 0 or None: none): the
            shortfall below it is added to the objective with ``soft_weight`` per mm (a
            pair's largest shortfall counts), so the path moves away from obstacles where that
            costs little energy. Hard constraints are never traded for it.
        soft_weight: weight of the soft shortfall, in energy units per mm.
        restoration: near feasibility, take steps that only cancel the violations (off for a
            solve that starts feasible and pursues the soft clearance).
    """

    margin_m: FloatArray | float = 0.005
    accept_margin_m: FloatArray | float | None = None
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
    soft_m: FloatArray | float | None = None
    soft_weight: float = 0.05
    restoration: bool = True


@dataclass(frozen=True)
class SQPResult(Generic[EvaluationT]):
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
    evaluation: EvaluationT
    feasible: bool
    iterations: int
    penalty: float
    attitude_residual_rad: float
    ee_residual: float
    min_clearance_m: float
    time_s: float


IterationCallback = Callable[[int, SQPEvaluation, float], None]


@dataclass
class _Iterate(Generic[EvaluationT]):
    """The state of a solve: the accepted point, μ, ρ and the iteration count."""

    X: FloatArray
    ev: EvaluationT
    mu: float
    rho: float
    it: int = 0
    last_drop: float = np.inf  # relative energy drop of the last accepted step
    qp: QPReuse = field(default_factory=QPReuse)  # the last QP, for a smaller trust region


@dataclass(frozen=True)
class _Trial(Generic[EvaluationT]):
    """A trial step of the trust region.

    Attributes:
        step: (K·n,) the step; ev: the point it reaches.
        ratio: true over predicted drop of the merit; model_drop: the predicted drop.
    """

    step: FloatArray
    ev: EvaluationT
    ratio: float
    model_drop: float


def _met(e: SQPEvaluation, accept_m: FloatArray, tol_att: float, tol_ee: float) -> bool:
    """Whether the clearance, end-effector and attitude residuals are within the tolerances."""
    prox = e.prox
    dist_ok = (not prox.distance.size) or bool(np.all(prox.distance
                                                      >= accept_m[prox.pair] - 1e-9))
    ee_ok = (not e.r_ee.size) or float(np.max(np.abs(e.r_ee))) <= tol_ee
    return bool(np.max(np.abs(e.r_att)) <= tol_att and ee_ok and dist_ok)


def solve_sqp(problem: SQPProblem[EvaluationT], X0: FloatArray, opts: SQPOptions | None = None,
              callback: IterationCallback | None = None) -> SQPResult[EvaluationT]:
    """Minimise the path energy subject to the steering constraints, from X0.

    Args:
        problem: constraints and samples (:class:`~.problem.SteerProblem`, or any
            :class:`~.sqp_problem.SQPProblem`).
        X0: initial variables (K, n) (the seed path).
        opts: settings.
        callback: called after every accepted step with (iteration, evaluation, μ).
    """
    t0 = time.perf_counter()
    o = opts or SQPOptions()
    p = problem
    merit = Merit(p, o.margin_m)
    metric = qp_metric(p, merit, o.limit_margin_rad)
    if p.clearance is not None:
        p.clearance.reset()  # every pair at the first evaluation
    X = np.array(X0, dtype=float)
    st = _Iterate(X, p.evaluate(X), o.penalty, o.trust_radius_rad)
    aim = per_pair(p, o.margin_m)
    accept = aim if o.accept_margin_m is None else per_pair(p, o.accept_margin_m)

    def ok(e: SQPEvaluation) -> bool:
        return _met(e, accept, o.tol_att_rad, o.tol_ee)

    def restoring(e: SQPEvaluation) -> bool:
        return o.restoration and _met(e, accept, o.restore_att_rad, 10.0 * o.tol_ee)

    if o.soft_m is not None:
        merit.soft = per_pair(p, o.soft_m)
        merit.soft_weight = o.soft_weight if np.any(merit.soft > 0) else 0.0

    while st.it < o.max_iterations:
        if ok(st.ev) and (st.last_drop < o.energy_rtol or restoring(st.ev)):
            break
        if o.max_sample_step_rad > 0 and _refine_grid(p, st.ev, o):
            st.ev = p.evaluate(st.X)
        # near feasibility, restoration: steps that only cancel the violations (minimum norm in
        # the energy's metric), so that the last digits converge like Newton's method instead
        # of trading energy against curvature the QP does not see; there the clearance only
        # has to stay above the accepted margin (measured against the aim, GJK's last digits
        # would be noise in the merit)
        w = 0.0 if restoring(st.ev) else 1.0
        merit.margin = accept - 1e-9 if w == 0.0 else aim
        lin = linearise(p, st.ev, o.max_rows_per_pair)
        if _trust_region_step(p, merit, metric, lin, st, o, w, callback):
            continue
        st.last_drop = 0.0  # no step improves the merit: done if feasible
        if ok(st.ev) or st.mu >= o.max_penalty:
            break
        st.mu *= 10.0
        st.rho = max(st.rho, 1e-3)
    ev = st.ev
    dmin = float(ev.prox.min_per_sample.min()) if ev.prox.min_per_sample.size else np.inf
    return SQPResult(st.X, ev, ok(ev), st.it, st.mu, float(np.linalg.norm(ev.r_att)),
                     float(np.linalg.norm(ev.r_ee)) if ev.r_ee.size else 0.0, dmin,
                     time.perf_counter() - t0)


def _trust_region_step(p: SQPProblem[EvaluationT], merit: Merit, metric: QPMetric,
                       lin: Linearised, st: _Iterate[EvaluationT], o: SQPOptions, w: float,
                       callback: IterationCallback | None) -> bool:
    """QPs of shrinking trust regions until a step is accepted (True; ``st`` moves on)."""
    K, n = p.path.K, p.path.n_joints
    while st.it < o.max_iterations and st.rho >= o.min_trust_radius_rad:
        st.it += 1
        step, model_drop = qp_step(merit, st.ev, lin, metric, p, QPWeights(st.mu, st.rho, w),
                                   st.qp)
        if step is None:
            st.rho *= 0.5
            continue
        if model_drop <= 1e-12 * max(1.0, abs(merit(st.ev, st.mu, w))):
            return False  # the model sees no progress at this μ
        ev_new = p.evaluate(st.X + step.reshape(K, n))
        ratio = (merit(st.ev, st.mu, w) - merit(ev_new, st.mu, w)) / model_drop
        if ratio <= 0.25:
            trial = _corrected(p, merit, metric, lin, st,
                               _Trial(step, ev_new, ratio, model_drop), w)
            step, ev_new, ratio = trial.step, trial.ev, trial.ratio
        if ratio > 0.25:
            e_old = merit.objective(st.ev)
            st.X, st.ev = ev_new.X, ev_new
            st.last_drop = (e_old - merit.objective(st.ev)) / max(abs(e_old), 1e-12)
            if ratio > 0.75 and np.max(np.abs(step)) > 0.9 * st.rho:
                st.rho = min(2.0 * st.rho, 1.0)
            if callback is not None:
                callback(st.it, st.ev, st.mu)
            return True
        st.rho *= 0.25 if ratio < 0.0 else 0.5
    return False


def _corrected(p: SQPProblem[EvaluationT], merit: Merit, metric: QPMetric, lin: Linearised,
               st: _Iterate[EvaluationT], trial: _Trial[EvaluationT], w: float
               ) -> _Trial[EvaluationT]:
    """A poor trial after a second-order correction, if that is better (else the trial).

    The correction (Maratos effect) cancels the equality residuals left at the trial point by
    a minimum-norm step in the energy's metric, kept within the joint limits.
    """
    ev_new = trial.ev
    soc = _second_order_correction(ev_new, lin, metric)
    if soc is None:
        return trial
    K, n = p.path.K, p.path.n_joints
    lo, hi = metric.lo, metric.hi
    X_new = ev_new.X
    X_soc = X_new + soc.reshape(K, n)
    X_soc[:-1] = np.clip(X_soc[:-1], lo, hi)  # the correction keeps the limits
    X_soc[-1] = np.clip(p.goal_joints + X_soc[-1], lo, hi) \
        - p.goal_joints if p.free_goal else 0.0
    soc = (X_soc - X_new).reshape(-1)
    ev_soc = p.evaluate(X_soc)
    ratio_soc = (merit(st.ev, st.mu, w) - merit(ev_soc, st.mu, w)) / trial.model_drop
    if ratio_soc > trial.ratio:
        return _Trial(trial.step + soc, ev_soc, ratio_soc, trial.model_drop)
    return trial


def _refine_grid(p: SQPModel, ev: SQPEvaluation, o: SQPOptions) -> bool:
    """Add uniform samples where the joints move more than allowed between samples."""
    step = float(np.max(np.abs(np.diff(ev.theta, axis=0))))
    if step <= o.max_sample_step_rad or p.u.size >= o.max_samples:
        return False
    rate = step * (p.u.size - 1)
    n = int(min(o.max_samples, np.ceil(2.0 * rate / o.max_sample_step_rad) + 1))
    p.set_samples(np.unique(np.concatenate([p.u, np.linspace(0.0, 1.0, n)])))
    return True


def _second_order_correction(ev: SQPEvaluation, lin: Linearised, metric: QPMetric
                             ) -> FloatArray | None:
    """δ = −H⁻¹Jᵀ(JH⁻¹Jᵀ)⁻¹·r at a trial point: its equality residuals r to first order."""
    J = np.vstack([lin.J_att, lin.J_ee])[:, metric.free_idx]
    r = np.concatenate([ev.r_att, ev.r_ee])
    if not r.size:
        return None
    try:
        return min_norm_step(metric.H_inv @ J.T, J, r, metric.free_idx, metric.nx)
    except np.linalg.LinAlgError:
        return None
