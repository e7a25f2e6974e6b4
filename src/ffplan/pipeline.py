"""From a scenario to a verified plan: the whole chain of DESIGN.md's data flow."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ffplan._types import FloatArray
from ffplan.collision import CollisionOptions, CollisionScene
from ffplan.bases.rotations import (
    quat_geodesic,
    quat_to_matrix,
    quat_to_zyx,
    yaw_to_matrix,
    zyx_to_quat,
)
from ffplan.dynamics.propagation import default_threads
from ffplan.dynamics.state import attitude_to_quat, com_in_base
from ffplan.dynamics.system import FreeFloatingSystem, SystemOptions
from ffplan.errors import InfeasibleStartError, ScenarioError
from ffplan.optimize.steer import SteerResult
from ffplan.planning.birrt import BiRRTOptions, PlannerResult, ProgressFn, build_birrt
from ffplan.preflight import scenario_chaser
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.ik import end_effector_pose, solve_goal_joints
from ffplan.scenario import Scenario
from ffplan.simulation.replay import ReplayResult, replay_joint_path
from ffplan.trajectory import (
    ArrivalResult,
    ArrivalTarget,
    TimedTrajectory,
    exact_arrival,
    joint_path_from_trees,
    moving_average,
    time_parametrize,
)


@dataclass
class Problem:
    """A scenario turned into a model, a collision scene, start and goal states."""

    scenario: Scenario
    chaser: ChaserModel
    scene: CollisionScene
    system: FreeFloatingSystem
    r_cm: FloatArray
    start_att: FloatArray  # yaw (1,) or quaternion (4,)
    goal_att: FloatArray
    start_joints: FloatArray
    goal_joints: FloatArray
    goal_ee: FloatArray  # (3,)
    x_start: FloatArray
    x_goal: FloatArray


@dataclass
class PlanOutcome:
    """A finished plan: trees, trajectory, replay and the summary (DESIGN.md keys)."""

    problem: Problem
    result: PlannerResult
    trajectory: TimedTrajectory
    replay: ReplayResult
    summary: dict[str, Any] = field(default_factory=dict)


def load_problem(scenario: Scenario, n_threads: int | None = None) -> Problem:
    """Load the robot, place the system CoM, solve the goal joints, check start and goal.

    Raises:
        ModelError, ScenarioError, InfeasibleStartError, UnreachableGoalError.
    """
    where = str(scenario.path) if scenario.path else "<scenario>"
    chaser = scenario_chaser(scenario)
    n = chaser.n_joints
    if scenario.start_joints.size != n:
        raise ScenarioError(f"{where}: [start] joints: expected {n} values (joints "
                            f"{', '.join(chaser.joint_names)}), got {scenario.start_joints.size}")
    p = scenario.planner
    nt = n_threads or default_threads()
    self_coll = p.self_collision if p.self_collision is not None else chaser.base != "planar"
    scene = CollisionScene(chaser, scenario.obstacles,
                           CollisionOptions(method=p.collision, h_rrt=p.h_rrt,
                                            self_collision=self_coll,
                                            margin_m=p.clearance), n_threads=nt)
    start_att = attitude_to_quat(chaser, scenario.start_attitude)
    goal_att = attitude_to_quat(chaser, scenario.goal_attitude)
    planar = chaser.base == "planar"
    if planar:
        start_att = np.array([scenario.start_attitude[0]])
        goal_att = np.array([scenario.goal_attitude[0]])
    R0 = yaw_to_matrix(start_att[0]) if planar else quat_to_matrix(start_att)
    Rf = yaw_to_matrix(goal_att[0]) if planar else quat_to_matrix(goal_att)
    # CS_ine is at the start position of the satellite frame (section 5)
    r_cm = R0 @ com_in_base(chaser, scenario.start_joints)
    _check_state(scene, chaser, scenario.start_joints, start_att, r_cm, "[start] joints", where)
    if scenario.goal_joints is not None:
        if scenario.goal_joints.size != n:
            raise ScenarioError(f"{where}: [goal] joints: expected {n} values")
        goal_joints = scenario.goal_joints
    else:
        target, target_rot = goal_end_effector_target(scenario, planar)
        goal_joints = solve_goal_joints(
            chaser, target, Rf, r_cm, scenario.start_joints, target_rotation=target_rot,
            is_free=goal_checker(scene, chaser, goal_att, r_cm))
    _check_state(scene, chaser, goal_joints, goal_att, r_cm, "[goal]", where)
    _check_damping(chaser, scenario, goal_joints, where)
    goal_ee = end_effector_pose(chaser, goal_joints, Rf, r_cm)[0]
    center = (
        np.array([0.5 * (start_att[0] + goal_att[0])]) if planar
        else _slerp_half(start_att, goal_att)
    )
    sys_opts = SystemOptions(k_rk=p.k_rk, t_rk_s=p.t_rk, u_rrt_nm=p.u_rrt, g_rrt=p.g_rrt,
                             zeta=p.zeta, attitude_range_rad=np.deg2rad(p.attitude_range_deg),
                             joint_rate_range=p.joint_rate_range, control_subset=p.control_subset)
    system = FreeFloatingSystem(chaser, scene, r_cm, sys_opts, center, n_threads=nt)
    zeros = np.zeros(chaser.model.nv)
    x_start = system.pack(scenario.start_joints, zeros, start_att)
    x_goal = system.pack(goal_joints, zeros, goal_att)
    for key, x in (("[start]", x_start), ("[goal]", x_goal)):
        if not bool(system.is_valid(x[None, :])[0]):
            raise InfeasibleStartError(
                f"{where}: {key}: the configuration is closer than the planning clearance "
                f"({p.clearance} m) to an obstacle, so its tree cannot grow; move it or lower "
                "[planner] clearance")
    return Problem(scenario, chaser, scene, system, r_cm, start_att, goal_att,
                   scenario.start_joints.astype(float), np.asarray(goal_joints, dtype=float),
                   goal_ee, x_start, x_goal)


def goal_end_effector_target(scenario: Scenario, planar: bool
                             ) -> tuple[FloatArray, FloatArray | None]:
    """The ``[goal]`` end-effector position (3,) in CS_ine and rotation (3, 3) or None."""
    assert scenario.goal_end_effector is not None
    target = np.zeros(3)
    target[: scenario.goal_end_effector.size] = scenario.goal_end_effector
    att = scenario.goal_end_effector_attitude
    if att is None:
        return target, None
    return target, yaw_to_matrix(att[0]) if planar else quat_to_matrix(zyx_to_quat(att))


def goal_checker(scene: CollisionScene, chaser: ChaserModel, goal_att: FloatArray,
                 r_cm: FloatArray, with_margin: bool = False) -> Callable[[FloatArray], bool]:
    """Whether joints are collision-free at the goal attitude (for the goal's IK)."""
    def is_free(theta: FloatArray) -> bool:
        q = _configuration(chaser, theta, goal_att, r_cm)
        return not bool(scene.collides(q[None, :], with_margin=with_margin)[0])
    return is_free


def _check_damping(chaser: ChaserModel, scenario: Scenario, goal_joints: FloatArray,
                   where: str) -> None:
    """Refuse a G_RRT whose damping phase RK4 cannot integrate stably for this robot."""
    from ffplan.dynamics.inverse import damping_gain_limit

    p = scenario.planner
    rng = np.random.default_rng(0)
    lo = np.maximum(chaser.lower_limits, -np.pi)
    hi = np.minimum(chaser.upper_limits, np.pi)
    thetas = np.vstack([scenario.start_joints, goal_joints, rng.uniform(lo, hi, (16, lo.size))])
    limit = damping_gain_limit(chaser, thetas, p.t_rk)
    if abs(p.g_rrt) >= limit:
        raise ScenarioError(
            f"{where}: [planner] g_rrt: {p.g_rrt} is unstable for this robot at t_rk = {p.t_rk} s"
            f" (RK4 needs |g_rrt| < {limit:.3g}); use e.g. g_rrt = {-0.5 * limit:.2g}"
        )


def _slerp_half(qa: FloatArray, qb: FloatArray) -> FloatArray:
    if np.dot(qa, qb) < 0:
        qb = -qb
    m = qa + qb
    return m / np.linalg.norm(m)


def _configuration(chaser: ChaserModel, theta: FloatArray, att: FloatArray, r_cm: FloatArray
                   ) -> FloatArray:
    from ffplan.dynamics.state import configuration

    coords = att[0] if chaser.base == "planar" else att
    return configuration(chaser, theta, coords, r_cm)


def _check_state(scene: CollisionScene, chaser: ChaserModel, theta: FloatArray, att: FloatArray,
                 r_cm: FloatArray, key: str, where: str) -> None:
    lo, hi = chaser.lower_limits, chaser.upper_limits
    for name, x, a, b in zip(chaser.joint_names, theta, lo, hi, strict=True):
        if not a < x < b:
            raise InfeasibleStartError(
                f"{where}: {key}: joint {name} = {x:.4f} is outside its limits ({a:.4f}, {b:.4f})"
            )
    q = _configuration(chaser, theta, att, r_cm)
    pairs = scene.colliding_pairs(q)
    if pairs:
        raise InfeasibleStartError(
            f"{where}: {key}: the configuration collides ({', '.join(pairs)})")


def attitude_error_deg(chaser: ChaserModel, att: FloatArray, goal: FloatArray) -> float:
    """Eq. 27 (planar |Δψ|) or the geodesic angle in 3D, degrees."""
    if chaser.base == "planar":
        return float(np.rad2deg(abs(float(np.asarray(att).reshape(-1)[0]) - float(goal[0]))))
    return float(np.rad2deg(quat_geodesic(np.asarray(att), goal)))


def attitude_interface(chaser: ChaserModel, att: FloatArray) -> list[float]:
    """Attitude as in the scenario: [ψ] or ZYX Euler."""
    if chaser.base == "planar":
        return [float(np.asarray(att).reshape(-1)[0])]
    return [float(x) for x in quat_to_zyx(np.asarray(att))]


def plan(scenario: Scenario, progress: ProgressFn | None = None,
         n_threads: int | None = None) -> PlanOutcome:
    """Plan, connect, smooth, time-scale, compute torques and replay a scenario."""
    t_total = time.perf_counter()
    problem = load_problem(scenario, n_threads)
    p = scenario.planner
    if p.algorithm == "rrt":
        return _plan_rrt(problem, progress, t_total)
    if p.algorithm == "apf":
        return _plan_apf(problem, progress, t_total)
    if p.algorithm == "optimize":
        return _plan_optimize(problem, t_total)
    if p.algorithm != "birrt":
        raise ScenarioError(f"unknown planner '{p.algorithm}'; use birrt, rrt, apf or optimize")
    opts = BiRRTOptions(n_vertices=p.n_vertices, k_bi=p.k_bi, batch_size=p.batch_size,
                        seed=p.seed)
    result = build_birrt(problem.system, problem.x_start, problem.x_goal, opts, progress)
    ia, ib = result.pair
    path = joint_path_from_trees(problem.system, result.trees[0], result.trees[1], ia, ib)
    return finish(problem, result, path.t, path.theta, path.t_connect, t_total)


def _plan_rrt(problem: Problem, progress: ProgressFn | None, t_total: float) -> PlanOutcome:
    """One-directional RRT (section 5): the vertex whose end effector is closest to the goal."""
    from ffplan.planning.rrt import build_rrt
    from ffplan.trajectory import joint_path_one_tree

    system, p = problem.system, problem.scenario.planner
    fid = problem.chaser.ee_frame_id
    frame = problem.chaser.model.frames[fid]

    def score(states: FloatArray) -> FloatArray:
        theta = system.theta(states)
        pts = system.kinematics.points(theta, [int(frame.parentJoint)],
                                       np.array([frame.placement.translation]))[:, 0]
        com = system.kinematics.center_of_mass(theta)
        R = system.rotation(states)
        ee = problem.r_cm + np.einsum("bij,bj->bi", R, pts - com)
        return np.linalg.norm(ee - problem.goal_ee, axis=1)

    n_ver = p.rrt_n_vertices or p.n_vertices
    result = build_rrt(system, problem.x_start, n_ver, score, seed=p.seed,
                       batch_size=p.batch_size, progress=progress)
    path = joint_path_one_tree(system, result.trees[0], result.pair[0])
    return finish(problem, result, path.t, path.theta, None, t_total)


def _plan_apf(problem: Problem, progress: ProgressFn | None, t_total: float) -> PlanOutcome:
    """Artificial potential field baseline (section 5): the end effector to the target only.

    The descent's states become a one-branch tree (trees.npz), d_AB is null and n_AB 0.
    """
    from ffplan.dynamics.workspace import ChaserWorkspace
    from ffplan.planning.apf import APFOptions, plan_apf
    from ffplan.planning.birrt import Timings
    from ffplan.planning.tree import Tree

    system, p = problem.system, problem.scenario.planner
    dim = 2 if problem.chaser.base == "planar" else 3
    apf = plan_apf(ChaserWorkspace(system), problem.x_start, problem.goal_ee[:dim],
                   APFOptions(dt_s=p.t_rk, seed=p.seed), progress)
    tree = Tree(system, problem.x_start, +1, system.n)
    m = apf.states.shape[0]
    if m > 1:
        tree.add(apf.states[1:], np.arange(m - 1), apf.torques)
    timings = Timings(dynamics=apf.time_dynamics_s, collision=apf.time_distances_s,
                      total=apf.time_s)
    result = PlannerResult(apf.success, apf.reason, [tree], (m - 1, -1), float("nan"), 0,
                           apf.simulated_steps, timings)
    outcome = finish(problem, result, apf.t, system.theta(apf.states), None, t_total,
                     smooth=False)
    outcome.summary["d_ab"] = None
    outcome.summary["apf"] = {"escapes": apf.escapes, "simulated_steps": apf.simulated_steps,
                              "min_distance_m": apf.min_distance_m,
                              "planner_end_effector_error_m": apf.final_error_m}
    return outcome


def _plan_optimize(problem: Problem, t_total: float) -> PlanOutcome:
    """Seeded, constrained path optimisation (:mod:`ffplan.optimize`)."""
    from ffplan.optimize.planner import plan_path
    from ffplan.planning.birrt import Timings
    from ffplan.planning.tree import Tree

    t0 = time.perf_counter()
    steered = plan_path(problem)
    elapsed = time.perf_counter() - t0
    tree = Tree(problem.system, problem.x_start, +1, problem.system.n)
    result = PlannerResult(steered.success, steered.reason, [tree], (0, -1), float("nan"), 0,
                           int(steered.report.get("iterations", 0)), Timings(total=elapsed))
    t_path, theta = _steered_timing(problem, steered)
    outcome = finish(problem, result, t_path, theta, None, t_total, smooth=False,
                     steering=steered)
    outcome.summary["d_ab"] = None
    return outcome


#: joint rate (rad/s) of an optimised path when the scenario sets no duration or torque limits
DEFAULT_PEAK_JOINT_RATE = 0.1


def _steered_timing(problem: Problem, steered: SteerResult) -> tuple[FloatArray, FloatArray]:
    """(nominal sample times, path) of a steered path: the output samples at sample_dt."""
    dt = problem.scenario.sample_dt_s
    t_path = steered.u * (dt * (steered.u.size - 1))
    return t_path, steered.theta


def _duration(problem: Problem, t_path: FloatArray, theta: FloatArray,
              default_rate: float | None) -> float | None:
    """Duration (s) honouring the scenario, the URDF velocity limits and a default peak rate."""
    peak = np.max(np.abs(np.gradient(theta, t_path, axis=0)), axis=0)  # rad/s at nominal
    T0 = float(t_path[-1])
    wanted = problem.scenario.duration_s
    vel = np.asarray(problem.chaser.model.velocityLimit[problem.chaser.nv_base :], dtype=float)
    need = [T0 * float(np.max(peak / vel))] if np.all(vel > 0) and np.all(np.isfinite(vel)) \
        else []
    if wanted is None and problem.scenario.torque_limits is None and default_rate is not None:
        need.append(T0 * float(np.max(peak)) / default_rate)
    if wanted is not None:
        need.append(wanted)
    return max(need) if need else None


def finish(problem: Problem, result: PlannerResult, t_path: FloatArray, theta_path: FloatArray,
           t_connect: float | None, t_total: float, smooth: bool = True,
           steering: SteerResult | None = None) -> PlanOutcome:
    """Smooth, re-check, time-scale, compute torques, replay and summarise a joint path.

    ``smooth=False`` skips the moving average, for paths that are already integrated
    trajectories (APF): averaging the point-reflected start of a motion that accelerates from
    rest bends it, and the spline turns that bend into a torque spike at t = 0.
    """
    scenario, chaser = problem.scenario, problem.chaser
    p = scenario.planner
    if np.asarray(t_path).size < 2 or float(np.ptp(t_path)) <= 0.0:
        # the trees never grew: a path of one state (every candidate collided or left the
        # limits); written as a failed plan that stays at the start
        t_path = np.array([0.0, scenario.sample_dt_s])
        theta_path = np.vstack([np.asarray(theta_path, dtype=float).reshape(-1, chaser.n_joints)
                                [:1]] * 2)
        result = PlannerResult(False, "the trees did not grow: every candidate left the joint "
                               "limits or collided", result.trees, result.pair, result.d_ab,
                               result.n_ab, result.iterations, result.timings)
        t_connect, smooth = None, False
    theta_s = moving_average(theta_path, p.smoothing_window) if smooth else theta_path
    arrival = None
    duration = scenario.duration_s
    if p.exact_arrival and t_connect is not None:  # closes the connection gap of T_AB
        arrival = correct_arrival(problem, t_path, theta_s, t_connect)
        theta_s = arrival.theta_path
        if not arrival.converged:  # the optimiser steers what the trees leave
            from ffplan.optimize.planner import steer_arrival

            steering = steer_arrival(problem, theta_s)
            if steering.success:
                t_new, theta_s = _steered_timing(problem, steering)
                t_connect = None
                duration = duration if duration is not None else float(t_path[-1])
                t_path = t_new
    if steering is not None and steering.success:
        duration = _duration(problem, t_path, theta_s,
                             DEFAULT_PEAK_JOINT_RATE if scenario.planner.algorithm == "optimize"
                             else None) if duration is None else duration
    traj = time_parametrize(chaser, t_path, theta_s, duration=duration,
                            torque_limits=scenario.torque_limits,
                            sample_dt=scenario.sample_dt_s,
                            t_connect=t_connect)
    att0 = problem.start_att[0] if chaser.base == "planar" else problem.start_att
    replay = replay_joint_path(chaser, traj.theta, att0, problem.r_cm)
    summary = summarize(problem, result, traj, replay, time.perf_counter() - t_total)
    _add_arrival_summary(summary, arrival)
    _add_steering_summary(problem, summary, steering)
    return PlanOutcome(problem, result, traj, replay, summary)


def _add_steering_summary(problem: Problem, summary: dict[str, Any],
                          steering: SteerResult | None) -> None:
    """``straight_path_gap_deg`` and the ``steering`` block of summary.json."""
    from ffplan.optimize.gap import straight_path_gap_deg

    summary["straight_path_gap_deg"] = straight_path_gap_deg(
        problem.chaser, problem.start_joints, problem.goal_joints, problem.start_att,
        problem.goal_att)
    if steering is None:
        summary["steering"] = {"enabled": False}
        return
    summary["steering"] = {"enabled": True, "success": steering.success,
                           "reason": steering.reason, **steering.report}
    summary["timings_s"]["steering"] = steering.report.get("time_s")
    if steering.success:
        summary["goal_joints"] = [float(x) for x in steering.goal_joints]
        # the arrival stage took over: a failed exact arrival no longer applies
        kept = [r for r in summary["reason"].split("; ")
                if r and not r.startswith("exact arrival did not converge")]
        summary["reason"] = "; ".join(kept)
        summary["success"] = not kept
    elif steering.reason and steering.reason not in summary["reason"]:
        summary["reason"] = "; ".join(r for r in (summary["reason"], steering.reason) if r)


def correct_arrival(problem: Problem, t_path: FloatArray, theta_path: FloatArray,
                    t_connect: float | None) -> ArrivalResult:
    """The exact-arrival correction of a smoothed joint path (see trajectory.exact_arrival)."""
    target = ArrivalTarget(problem.start_att, problem.goal_att, problem.goal_joints,
                           problem.goal_ee, problem.r_cm)
    return exact_arrival(problem.chaser, problem.scene, t_path, theta_path, target,
                         sample_dt=problem.scenario.sample_dt_s, t_connect=t_connect)


def _add_arrival_summary(summary: dict[str, Any], arrival: ArrivalResult | None) -> None:
    """Uncorrected errors and the correction's report; a failed correction goes to reason."""
    if arrival is None:
        summary["uncorrected_end_effector_error_m"] = summary["final_end_effector_error_m"]
        summary["uncorrected_base_attitude_error_deg"] = summary["final_base_attitude_error_deg"]
        summary["exact_arrival"] = {"enabled": False}
        return
    summary["uncorrected_end_effector_error_m"] = arrival.uncorrected_end_effector_error_m
    summary["uncorrected_base_attitude_error_deg"] = arrival.uncorrected_base_attitude_error_deg
    summary["exact_arrival"] = arrival.summary()
    summary["timings_s"]["exact_arrival"] = arrival.time_s
    if not arrival.converged:
        summary["reason"] = "; ".join(r for r in (summary["reason"], arrival.reason) if r)


def check_trajectory(problem: Problem, theta: FloatArray, q: FloatArray) -> tuple[bool, bool]:
    """(collision-free, within joint limits) at every sample of a replayed trajectory."""
    chaser = problem.chaser
    lo, hi = chaser.lower_limits, chaser.upper_limits
    within = bool(np.all((theta >= lo) & (theta <= hi)))
    free = not bool(np.any(problem.scene.collides(q)))
    return free, within


def summarize(problem: Problem, result: PlannerResult, traj: TimedTrajectory,
              replay: ReplayResult, total_s: float) -> dict[str, Any]:
    """The summary.json fields of DESIGN.md."""
    from ffplan.versions import versions

    scenario, chaser = problem.scenario, problem.chaser
    final_att = replay.att[-1]
    ee = replay.ee_position[-1]
    dim = 2 if chaser.base == "planar" else 3
    ee_err = float(np.linalg.norm(ee[:dim] - problem.goal_ee[:dim]))
    att_err = attitude_error_deg(chaser, final_att, problem.goal_att)
    free, within = check_trajectory(problem, traj.theta, replay.q)
    reasons = []
    if not result.success:
        reasons.append(result.reason)
    if ee_err > scenario.tol_end_effector_m:
        reasons.append(f"end-effector error {ee_err:.4g} m exceeds the tolerance "
                       f"{scenario.tol_end_effector_m} m")
    if att_err > scenario.tol_attitude_deg:
        reasons.append(f"base attitude error {att_err:.4g}° exceeds the tolerance "
                       f"{scenario.tol_attitude_deg}°")
    if not free:
        reasons.append("the smoothed trajectory collides")
    if not within:
        reasons.append("the smoothed trajectory leaves the joint limits")
    return {
        "success": not reasons,
        "reason": "; ".join(reasons),
        "planner": scenario.planner.algorithm,
        "seed": scenario.planner.seed,
        "n_vertices": scenario.planner.n_vertices,
        "d_ab": float(result.d_ab),
        "n_ab": int(result.n_ab),
        "planning_time_s": float(result.timings.total),
        "total_time_s": float(total_s),
        "final_end_effector": [float(x) for x in ee[:dim]],
        "final_base_attitude": attitude_interface(chaser, final_att),
        "final_end_effector_error_m": ee_err,
        "final_base_attitude_error_deg": att_err,
        "max_abs_torque_nm": float(np.max(np.abs(traj.tau))),
        "duration_s": traj.duration,
        "collision_free": free,
        "within_joint_limits": within,
        "model_urdf": "model.urdf",  # the run directory's copy (output.write_run)
        "joint_names": list(chaser.joint_names),
        "end_effector_frame": chaser.end_effector_frame,
        "goal_end_effector": [float(x) for x in problem.goal_ee[:dim]],
        "goal_base_attitude": attitude_interface(chaser, problem.goal_att),
        "goal_joints": [float(x) for x in problem.goal_joints],
        "start_joints": [float(x) for x in problem.start_joints],
        "base": chaser.base,
        "system_com": [float(x) for x in problem.r_cm],
        "t_connect_s": traj.t_connect,
        "tree_sizes": [t.size for t in result.trees],
        "timings_s": {
            "dynamics": result.timings.dynamics,
            "collision": result.timings.collision,
            "nearest_neighbours": result.timings.nearest,
            "tree_growth": result.timings.total,
        },
        "versions": versions(),
    }
