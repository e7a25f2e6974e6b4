"""The stages of one steering attempt after the first solve: continuation, the soft push, why.

* :func:`continuation`: when the direct solve stalls, aim the attitude constraint at fractions
  of the gap between what the seed reaches and the goal, each solve starting from the last;
* :func:`push_clear`: the soft clearance (``[planner] desired_clearance``): from a feasible
  solve, move away from the obstacles where that costs little joint motion;
* :func:`limiter`: what held the attitude back when no solve met the goal.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ffplan._types import FloatArray
from ffplan.optimize.problem import SteerProblem
from ffplan.optimize.sqp import SQPOptions, SQPResult, solve_sqp

#: largest joint motion of a path pushed towards the soft clearance, relative to the path
#: without it
MAX_MOTION_RATIO = 1.5
#: the push ends when an accepted step lowers energy + soft shortfall by less than this fraction
PUSH_RTOL = 1e-6


def continuation(prob: SteerProblem, X0: FloatArray, sqp_opts: SQPOptions,
                 fractions: tuple[float, ...]) -> tuple[SQPResult, int]:
    """Aim at fractions of the gap between the seed's final attitude and the goal."""
    kind = prob.kind
    goal = np.asarray(prob.task.goal_att, dtype=float)
    ev0 = prob.evaluate(X0, proximity=False)
    start = ev0.attitude.att[-1]  # the element the seed reaches
    X = X0
    its = 0
    res = None
    for alpha in fractions:
        prob.set_attitude_target(kind.coords(kind.interpolate(start, kind.element(goal), alpha)))
        res = solve_sqp(prob, X, sqp_opts)
        its += res.iterations
        if not res.feasible:
            break
        X = res.X
    prob.set_attitude_target(goal)
    assert res is not None  # continuation has at least one fraction
    return res, its


def push_clear(prob: SteerProblem, res: SQPResult, sqp_opts: SQPOptions, desired_m: float | None,
               aim: FloatArray, weight: float) -> tuple[SQPResult, int]:
    """The soft clearance: from a feasible solve, move away from the obstacles where cheap.

    A second solve from the feasible point adds the shortfall below ``desired_m`` (obstacle
    pairs; at least each pair's ``aim``) to the objective with ``weight`` per mm, and a third
    restores the residuals it leaves. The result is kept when it is feasible and its joint
    motion is at most ``MAX_MOTION_RATIO`` times the first's; otherwise the first solve stands.

    Returns:
        (the solve that stands, QP iterations spent).
    """
    if desired_m is None or not res.feasible or prob.clearance is None:
        return res, 0
    soft = np.where(prob.clearance.obstacle_pair, np.maximum(desired_m, aim), 0.0)
    if not np.any(soft > aim):
        return res, 0
    pushed = solve_sqp(prob, res.X, dataclasses.replace(
        sqp_opts, soft_m=soft, soft_weight=weight, restoration=False,
        energy_rtol=PUSH_RTOL))
    its = pushed.iterations
    if not pushed.feasible:  # the residuals the soft objective left: restored exactly
        pushed = solve_sqp(prob, pushed.X, sqp_opts)
        its += pushed.iterations
    if pushed.feasible and motion(prob, pushed.X) <= MAX_MOTION_RATIO * motion(prob, res.X):
        return pushed, its
    return res, its


def motion(prob: SteerProblem, X: FloatArray) -> float:
    """Joint motion (rad) of the path at the constraint samples: Σ ‖Δθ‖."""
    return float(np.sum(np.linalg.norm(np.diff(prob.smp.theta(X), axis=0), axis=1)))


def limiter(prob: SteerProblem, res: SQPResult, aim: FloatArray) -> str:
    """What held one attempt's attitude back: the closest pair at its aim, or the joint limits.

    It describes that attempt, not the task: another seed may pass the same pair.
    """
    ev = res.evaluation
    prox = ev.prox
    if prob.clearance is not None and prox.distance.size:
        tight = prox.distance < aim[prox.pair] + 1e-4
        if np.any(tight):
            rows = np.flatnonzero(tight)
            pair = int(prox.pair[rows[np.argmin(prox.distance[rows] - aim[prox.pair[rows]])]])
            return f"held back by the clearance of {prob.clearance.pair_label(pair)}"
    P = prob.path.control_points(res.X)
    lo, hi = prob.chaser.lower_limits, prob.chaser.upper_limits
    at = np.flatnonzero(np.any((P <= lo + 2e-3) | (P >= hi - 2e-3), axis=0))
    if at.size:
        names = ", ".join(prob.chaser.joint_names[j] for j in at)
        return f"held back by the joint limits of {names}"
    return "it stalled within its iteration budget"
