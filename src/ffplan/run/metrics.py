"""The measures of a plan: final errors (eq. 26–27), collisions and joint limits along it."""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray
from ffplan.scenario.problem import Problem
from ffplan.simulation.certify import ClearanceVerdict, MotionCertifier


def end_effector_error_m(problem: Problem, ee: FloatArray) -> float:
    """Eq. 26: a final end-effector position's (3,) distance from the goal (m).

    Measured in the dimensions the motion spans (planar: x and y).
    """
    dim = problem.chaser.kind.workspace_dim
    return float(np.linalg.norm(np.asarray(ee)[:dim] - problem.goal_ee[:dim]))


def attitude_error_deg(problem: Problem, att: FloatArray) -> float:
    """Eq. 27: a final attitude's error from the goal (planar |Δψ|, 3D the geodesic), deg."""
    kind = problem.chaser.kind
    return kind.error_deg(kind.element(np.asarray(att, dtype=float).reshape(-1)),
                          kind.element(problem.goal_att))


def clearance_verdict(problem: Problem, theta: FloatArray, q: FloatArray,
                      t: FloatArray | None = None) -> ClearanceVerdict:
    """Whether the continuous motion through the rows keeps every hard clearance (proven).

    Args:
        problem: the loaded problem (its scene holds the pairs and their clearances).
        theta: (N, n) joint rows.
        q: (N, nq) their replayed configurations.
        t: (N,) times of the rows (s), for the report.
    """
    att = problem.chaser.kind.layout.split_q(np.atleast_2d(q))[1]
    return MotionCertifier(problem.scene).certify(theta, att, problem.r_cm, t)


def check_trajectory(problem: Problem, theta: FloatArray, q: FloatArray,
                     t: FloatArray | None = None) -> tuple[bool, bool]:
    """(keeps its clearances along the continuous motion, within joint limits at every row).

    Joints move linearly between rows, so the limits hold between them when they hold at them.
    """
    return clearance_verdict(problem, theta, q, t).collision_free, within_limits(problem, theta)


def within_limits(problem: Problem, theta: FloatArray) -> bool:
    """Every row within the joint limits (so every instant: joints move linearly between)."""
    lo, hi = problem.chaser.lower_limits, problem.chaser.upper_limits
    return bool(np.all((theta >= lo) & (theta <= hi)))
