"""The measures of a plan: final errors (eq. 26–27), collisions and joint limits along it."""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray
from ffplan.scenario.problem import Problem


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


def check_trajectory(problem: Problem, theta: FloatArray, q: FloatArray) -> tuple[bool, bool]:
    """(collision-free, within joint limits) at every sample of a replayed trajectory."""
    chaser = problem.chaser
    lo, hi = chaser.lower_limits, chaser.upper_limits
    within = bool(np.all((theta >= lo) & (theta <= hi)))
    free = not bool(np.any(problem.scene.collides(q)))
    return free, within
