"""The straight joint path and the attitude it leaves: how much steering a task needs.

With zero momentum the base attitude at the end of a joint path depends only on the path's
geometry (section 4). The straight path start → goal joints is what a planner gets for free;
the goal attitude's geodesic distance from the attitude that path leaves (the *straight-path
gap*) is what it has to steer. A task with a gap of 0.4° needs almost nothing; 2–10° needs
real reorientation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ffplan._types import FloatArray
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import final_attitude

if TYPE_CHECKING:
    from ffplan.scenario.problem import Problem
    from ffplan.simulation.replay import ReplayResult

#: samples of the straight path used for the gap (RK4 per segment: converged far below 1e-9°)
STRAIGHT_SAMPLES = 2001


def smoothstep5(u: FloatArray) -> FloatArray:
    """Quintic ramp 0 → 1 on [0, 1] with zero slope and curvature at both ends."""
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return u**3 * (10.0 + u * (-15.0 + 6.0 * u))


def straight_path(theta_start: FloatArray, theta_goal: FloatArray, u: FloatArray) -> FloatArray:
    """The straight joint path at rest at both ends, sampled at path parameters u ∈ [0, 1].

    Returns:
        (N, n) joints, rad.
    """
    s = smoothstep5(u)[:, None]
    a, b = np.asarray(theta_start, dtype=float), np.asarray(theta_goal, dtype=float)
    return a[None, :] + s * (b - a)[None, :]


def straight_path_attitude(chaser: ChaserModel, theta_start: FloatArray, theta_goal: FloatArray,
                           start_att: FloatArray, kin: BatchKinematics | None = None
                           ) -> FloatArray:
    """Base attitude coordinates (yaw (1,) or quaternion (4,)) at the end of the straight path.

    Args:
        chaser: the system.
        theta_start: (n,) start joints, rad.
        theta_goal: (n,) goal joints, rad.
        start_att: start attitude coordinates (1,) or (4,).
        kin: the chaser's batched kinematics (made here when not given).
    """
    kin = kin or BatchKinematics(chaser.model, chaser.kind)
    u = np.linspace(0.0, 1.0, STRAIGHT_SAMPLES)
    path = straight_path(theta_start, theta_goal, u)
    att = final_attitude(kin, path[None], chaser.kind.element(start_att))
    return np.atleast_1d(np.asarray(att, dtype=float)).reshape(-1)


def straight_path_gap_deg(chaser: ChaserModel, theta_start: FloatArray, theta_goal: FloatArray,
                          start_att: FloatArray, goal_att: FloatArray) -> float:
    """The goal attitude's distance (deg, eq. 27) from what the straight joint path leaves."""
    kind = chaser.kind
    end = straight_path_attitude(chaser, theta_start, theta_goal, start_att)
    goal = kind.element(np.asarray(goal_att, dtype=float).reshape(-1))
    return kind.error_deg(kind.element(end), goal)


def straight_path_replay(problem: Problem) -> ReplayResult:
    """Base and end-effector motion along the straight joint path of a loaded problem."""
    from ffplan.simulation.replay import replay_joint_path

    u = np.linspace(0.0, 1.0, STRAIGHT_SAMPLES)
    path = straight_path(problem.start_joints, problem.goal_joints, u)
    att0 = problem.chaser.kind.element(problem.start_att)
    return replay_joint_path(problem.chaser, path, att0, problem.r_cm)


def straight_path_report(problem: Problem) -> dict[str, object]:
    """What the straight joint path of a loaded problem does (``ffplan info --gap``).

    Keys: ``straight_path_gap_deg``, the attitude it leaves and the goal (as in the scenario),
    the joint and end-effector travel, and its smallest clearance to the obstacles (m; < 0:
    it collides) with the pair that comes closest.
    """
    kind = problem.chaser.kind
    rep = straight_path_replay(problem)
    end = rep.att[-1]  # an element
    start, goal = kind.element(problem.start_att), kind.element(problem.goal_att)
    gap = kind.error_deg(end, goal)
    checks = rep.q[:: max(1, STRAIGHT_SAMPLES // 400)]
    names = problem.scene.geometry_model.geometryObjects
    best = (np.inf, "")
    for q in checks:
        for a, b, d, _, _ in problem.scene.pair_distances(q):
            if d < best[0]:
                best = (d, f"{names[a].name}–{names[b].name}")
    dim = kind.workspace_dim
    return {
        "straight_path_gap_deg": gap,
        "straight_path_final_base_attitude": kind.io.to_interface(end),
        "goal_base_attitude": kind.io.to_interface(goal),
        "start_goal_attitude_deg": kind.error_deg(start, goal),
        "goal_joints": [float(x) for x in problem.goal_joints],
        "joint_travel_rad": float(np.max(np.abs(problem.goal_joints - problem.start_joints))),
        "end_effector_travel_m": float(np.linalg.norm(rep.ee_position[-1, :dim]
                                                      - rep.ee_position[0, :dim])),
        "straight_path_min_clearance_m": float(best[0]) if np.isfinite(best[0]) else None,
        "straight_path_closest_pair": best[1],
    }
