"""A scenario turned into a problem: the model, the collision scene, the system, start and goal.

Start and goal are checked here (joint limits, collisions, the planning clearance, a damping
gain RK4 can integrate), so that every planner starts from states its tree can grow from.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ffplan._threads import plan_threads
from ffplan._types import FloatArray
from ffplan.collision import CollisionScene
from ffplan.dynamics.state import com_in_base, configuration
from ffplan.dynamics.system import FreeFloatingSystem
from ffplan.errors import InfeasibleStartError, ScenarioError, UnreachableGoalError
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.ik import IKGoal, end_effector_pose, goal_branches
from ffplan.robot.ik_branches import BranchSearch
from ffplan.robot.kinematics import BatchKinematics
from ffplan.scenario.limits import joint_limits
from ffplan.scenario.model import Scenario
from ffplan.scenario.preflight import scenario_chaser
from ffplan.simulation.replay import final_attitude
from ffplan.task import (
    BaseAttitudeGoal,
    CaptureGoal,
    EndEffectorGoal,
    JointGoal,
    Margins,
    Task,
    Tolerances,
)


@dataclass(frozen=True, kw_only=True)
class Problem(Task):
    """A scenario turned into a task: the model, the collision scene, start and typed goals.

    The planners and the optimiser read the :class:`~ffplan.task.Task`; the orchestrator also
    reads the scenario (timing, limits, the planner's settings, where it came from).
    """

    scenario: Scenario

    @property
    def where(self) -> str:
        """The scenario file, for messages."""
        return scenario_where(self.scenario)


def scenario_where(scenario: Scenario) -> str:
    """The scenario's file name (``<scenario>`` when it came from a dict)."""
    return str(scenario.path) if scenario.path else "<scenario>"


def load_problem(scenario: Scenario, n_threads: int | None = None) -> Problem:
    """Load the robot, place the system CoM, solve the goal joints, check start and goal.

    Args:
        scenario: the scenario.
        n_threads: threads of the batched dynamics, collision and nearest-neighbour calls
            (None: one, :mod:`ffplan._threads`); the results do not depend on it.

    Raises:
        ModelError, ScenarioError, InfeasibleStartError, UnreachableGoalError.
    """
    where = scenario_where(scenario)
    chaser = scenario_chaser(scenario)
    kind = chaser.kind
    if scenario.start_joints.size != chaser.n_joints:
        raise ScenarioError(f"{where}: [start] joints: expected {chaser.n_joints} values (joints "
                            f"{', '.join(chaser.joint_names)}), got {scenario.start_joints.size}")
    joint_limits(scenario, chaser)  # a time-optimal timing needs every joint's torque limit
    nt = plan_threads(n_threads)
    capture = _capture(scenario)
    scene = CollisionScene(chaser, scenario.obstacles, scenario.planner.collision,
                           n_threads=nt, target=capture.motion if capture else None)
    if capture is not None and capture.still:  # its obstacles stay where they are at t = 0
        scene = scene.at(0.0)
    # the target's obstacles where they are at the end: at t = 0 for the start, t_c for the goal
    goal_scene = scene.at(capture.t_c) if capture else scene
    start_att = kind.coords(kind.io.from_interface(scenario.start_attitude))
    goal_att = kind.coords(kind.io.from_interface(scenario.goal_attitude))
    # CS_ine is at the start position of the satellite frame (section 5)
    r_cm = _com_at_start(chaser, scenario.start_joints, start_att)
    _check_state(scene, chaser, scenario.start_joints, start_att, r_cm, "[start] joints", where)
    arm_goal = _arm_goal(scenario, chaser, capture)
    if scenario.goal_attitude_free:
        goal_att = _free_attitude(arm_goal, chaser, goal_scene, start_att, r_cm,
                                  (scenario.start_joints, where))
    branches = _goal_branches(arm_goal, scenario.start_joints, chaser, goal_scene, goal_att,
                              r_cm, where)
    goal_joints = arm_goal.joints if isinstance(arm_goal, JointGoal) else \
        _chosen(branches)
    _check_state(goal_scene, chaser, goal_joints, goal_att, r_cm, "[goal]", where)
    _check_damping(chaser, scenario, goal_joints, where)
    goal_ee = end_effector_pose(chaser, goal_joints, kind.matrix(kind.element(goal_att)),
                                r_cm)[0]
    _check_motion(scenario, chaser, goal_ee, start_att, goal_att, r_cm, where)
    center = kind.coords(kind.midpoint(kind.element(start_att), kind.element(goal_att)))
    system = FreeFloatingSystem(chaser, scene, r_cm, scenario.planner.system, center,
                                n_threads=nt)
    problem = Problem(
        chaser=chaser, scene=scene, system=system,
        start_joints=scenario.start_joints.astype(float), start_att=start_att, r_cm=r_cm,
        arm_goal=arm_goal, base_goal=BaseAttitudeGoal(goal_att, scenario.goal_attitude_free),
        goal_joints=np.asarray(goal_joints, dtype=float), goal_ee=goal_ee,
        tolerances=Tolerances(scenario.tol_end_effector_m, scenario.tol_attitude_deg),
        margins=Margins(scenario.planner.desired_clearance_m), goal_branches=branches,
        capture=capture, scenario=scenario)
    _check_clearance(problem, goal_scene, where)
    return problem


def _check_clearance(problem: Problem, goal_scene: CollisionScene, where: str) -> None:
    """Start and goal keep their hard clearances (the goal's in the scene at its time)."""
    for key, scene, x in (("[start]", problem.scene, problem.start_state),
                          ("[goal]", goal_scene, problem.goal_state)):
        q = problem.system.configurations(x[None, :])
        if bool(scene.collides(q, with_margin=True)[0]):
            close = scene.closer_than_margins(q[0])
            pairs = f": {', '.join(close[:3])}" if close else ""
            raise InfeasibleStartError(
                f"{where}: {key}: the configuration is closer than its clearance{pairs}, so "
                "its tree cannot grow; move it or lower [planner] clearance, "
                "self_clearance or the obstacle's clearance")


def _capture(scenario: Scenario) -> CaptureGoal | None:
    """The capture of ``[target]``'s grasp frame at ``[goal] capture_time`` (None: none)."""
    target, t_c = scenario.target, scenario.capture_time_s
    if target is None:
        return None
    assert t_c is not None and scenario.capture_tolerances is not None  # the reader's checks
    return target.capture(target.motion(), t_c, scenario.capture_tolerances)


def _arm_goal(scenario: Scenario, chaser: ChaserModel, capture: CaptureGoal | None
              ) -> JointGoal | EndEffectorGoal:
    """The arm's typed goal: ``[goal] joints``, ``[goal] end_effector``, or the capture's.

    A capture's is the grasp frame's pose at t_c (its rotation if the attitude is matched),
    moving with the grasp frame.
    """
    if capture is not None:
        p, R = capture.grasp.pose(capture.t_c)
        return EndEffectorGoal(p[0], R[0] if capture.match_attitude else None,
                               motion=capture.grasp)
    if scenario.goal_joints is not None:
        return JointGoal(scenario.goal_joints.astype(float))
    return EndEffectorGoal(*goal_end_effector_target(scenario, chaser))


def _check_motion(scenario: Scenario, chaser: ChaserModel, goal_ee: FloatArray,
                  start_att: FloatArray, goal_att: FloatArray, r_cm: FloatArray,
                  where: str) -> None:
    """Refuse a goal the start already meets (within the tolerances).

    A plan of no motion has no duration to scale: it came out as 4e-12 s with torques of
    1e13 N·m.
    """
    kind = chaser.kind
    start_ee = end_effector_pose(chaser, scenario.start_joints,
                                 kind.matrix(kind.element(start_att)), r_cm)[0]
    dim = kind.workspace_dim
    ee_error = float(np.linalg.norm(start_ee[:dim] - goal_ee[:dim]))
    att_error = kind.error_deg(kind.element(start_att), kind.element(goal_att))
    if ee_error <= scenario.tol_end_effector_m and att_error <= scenario.tol_attitude_deg:
        key = "[target] grasp_position" if scenario.target is not None else \
            "[goal] joints" if scenario.goal_joints is not None else "[goal] end_effector"
        raise ScenarioError(
            f"{where}: {key}: the start already meets the goal (end effector {ee_error:.3g} m "
            f"and satellite attitude {att_error:.3g} deg from it, within [tolerance]): there "
            "is no motion to plan")


def _com_at_start(chaser: ChaserModel, theta: FloatArray, start_att: FloatArray) -> FloatArray:
    """The system CoM in CS_ine, whose origin is the satellite frame at t = 0."""
    kind = chaser.kind
    return np.asarray(kind.matrix(kind.element(start_att)) @ com_in_base(chaser, theta))


def _goal_branches(arm_goal: JointGoal | EndEffectorGoal, start_joints: FloatArray,
                   chaser: ChaserModel, scene: CollisionScene, goal_att: FloatArray,
                   r_cm: FloatArray, where: str) -> BranchSearch | None:
    """The free-floating IK branches of an end-effector goal (None for a joint goal).

    ``scene`` is the scene at the goal's time (a capture's: its target's obstacles at t_c).
    """
    if isinstance(arm_goal, JointGoal):
        if arm_goal.joints.size != chaser.n_joints:
            raise ScenarioError(f"{where}: [goal] joints: expected {chaser.n_joints} values")
        return None
    kind = chaser.kind
    goal = IKGoal(arm_goal.position, kind.matrix(kind.element(goal_att)), r_cm,
                  arm_goal.rotation)
    try:
        return goal_branches(chaser, goal, start_joints,
                             is_free=goal_checker(scene, chaser, goal_att, r_cm),
                             keeps_clearance=goal_checker(scene, chaser, goal_att, r_cm,
                                                          with_margin=True),
                             clearance=goal_clearance(scene, chaser, goal_att, r_cm))
    except UnreachableGoalError as err:
        if not arm_goal.moving:
            raise
        raise UnreachableGoalError(f"{where}: [target] grasp_position: the grasp frame at "
                                   f"[goal] capture_time: {err}") from err


#: the free attitude's fixed point: at most this many IK rounds, done below this turn (rad)
FREE_ATTITUDE_ROUNDS = 20
FREE_ATTITUDE_TOL_RAD = 1e-12
#: samples of the straight joint path whose final attitude the free attitude is
STRAIGHT_SAMPLES = 2001


def _free_attitude(arm_goal: JointGoal | EndEffectorGoal, chaser: ChaserModel,
                   scene: CollisionScene, start_att: FloatArray, r_cm: FloatArray,
                   start: tuple[FloatArray, str]) -> FloatArray:
    """The satellite's attitude at t_c of a capture that leaves it free (state coordinates).

    The attitude the straight joint path to the goal leaves (zero momentum), which depends on
    the goal joints, which the inverse kinematics solves at that attitude: the fixed point of
    att → IK(grasp pose, att) → the straight path's final attitude, from the start's attitude.
    The optimiser then starts with no attitude gap. ``start``: the start joints and the
    scenario's name for messages.
    """
    theta0, where = start
    kind = chaser.kind
    kin = BatchKinematics(chaser.model, kind)
    s = np.linspace(0.0, 1.0, STRAIGHT_SAMPLES)[:, None]
    att = np.asarray(start_att, dtype=float)
    for _ in range(FREE_ATTITUDE_ROUNDS):
        goal = _chosen(_goal_branches(arm_goal, theta0, chaser, scene, att, r_cm, where))
        path = theta0 + s * (goal - theta0)
        end = kind.coords(np.asarray(final_attitude(kin, path[None],
                                                    kind.element(start_att)))[0])
        turn = float(np.linalg.norm(kind.between(kind.element(att), kind.element(end))))
        att = end
        if turn <= FREE_ATTITUDE_TOL_RAD:
            break
    return att


def _chosen(branches: BranchSearch | None) -> FloatArray:
    """The joints of the branch the search chose (an end-effector goal has branches)."""
    assert branches is not None
    return branches.branches[0].joints


def goal_end_effector_target(scenario: Scenario, chaser: ChaserModel
                             ) -> tuple[FloatArray, FloatArray | None]:
    """The ``[goal]`` end-effector position (3,) in CS_ine and rotation (3, 3) or None."""
    kind = chaser.kind
    assert scenario.goal_end_effector is not None
    target = np.zeros(3)
    target[: scenario.goal_end_effector.size] = scenario.goal_end_effector
    att = scenario.goal_end_effector_attitude
    if att is None:
        return target, None
    return target, kind.matrix(kind.io.from_interface(att))


def goal_checker(scene: CollisionScene, chaser: ChaserModel, goal_att: FloatArray,
                 r_cm: FloatArray, with_margin: bool = False) -> Callable[[FloatArray], bool]:
    """Whether joints are collision-free at the goal attitude (for the goal's IK)."""
    def is_free(theta: FloatArray) -> bool:
        q = configuration(chaser, theta, goal_att, r_cm)
        return not bool(scene.collides(q[None, :], with_margin=with_margin)[0])
    return is_free


def goal_clearance(scene: CollisionScene, chaser: ChaserModel, goal_att: FloatArray,
                   r_cm: FloatArray) -> Callable[[FloatArray], float]:
    """The smallest pair distance (m) of joints at the goal attitude (the IK tie-break)."""
    def distance(theta: FloatArray) -> float:
        return scene.min_distance(configuration(chaser, theta, goal_att, r_cm))
    return distance


def _check_damping(chaser: ChaserModel, scenario: Scenario, goal_joints: FloatArray,
                   where: str) -> None:
    """Refuse a G_RRT whose damping phase RK4 cannot integrate stably for this robot."""
    from ffplan.dynamics.inverse import damping_gain_limit

    p = scenario.planner
    rng = np.random.default_rng(0)
    lo = np.maximum(chaser.lower_limits, -np.pi)
    hi = np.minimum(chaser.upper_limits, np.pi)
    thetas = np.vstack([scenario.start_joints, goal_joints, rng.uniform(lo, hi, (16, lo.size))])
    limit = damping_gain_limit(chaser, thetas, p.system.t_rk_s)
    if abs(p.system.g_rrt) >= limit:
        raise ScenarioError(
            f"{where}: [planner] g_rrt: {p.system.g_rrt} is unstable for this robot at "
            f"t_rk = {p.system.t_rk_s} s"
            f" (RK4 needs |g_rrt| < {limit:.3g}); use e.g. g_rrt = {-0.5 * limit:.2g}"
        )


def _check_state(scene: CollisionScene, chaser: ChaserModel, theta: FloatArray, att: FloatArray,
                 r_cm: FloatArray, key: str, where: str) -> None:
    lo, hi = chaser.lower_limits, chaser.upper_limits
    for name, x, a, b in zip(chaser.joint_names, theta, lo, hi, strict=True):
        if not a < x < b:
            raise InfeasibleStartError(
                f"{where}: {key}: joint {name} = {x:.4f} is outside its limits ({a:.4f}, {b:.4f})"
            )
    pairs = scene.colliding_pairs(configuration(chaser, theta, att, r_cm))
    if pairs:
        raise InfeasibleStartError(
            f"{where}: {key}: the configuration collides ({', '.join(pairs)})")
