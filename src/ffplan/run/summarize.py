"""Building a plan's :class:`RunSummary` from its parts, once, when the plan is finished."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ffplan.optimize.gap import straight_path_gap_deg
from ffplan.optimize.steer import SteerResult
from ffplan.planning import FieldRecord, Solution, TreeRecord
from ffplan.planning.failures import Failure, reason_text
from ffplan.run.capture import capture_failures, capture_report
from ffplan.run.failures import (
    AttitudeOff,
    ClearancesNotKept,
    EndEffectorOff,
    JointLimitsLeft,
    TimingLimitsExceeded,
)
from ffplan.run.metrics import (
    attitude_error_deg,
    clearance_verdict,
    end_effector_error_m,
    within_limits,
)
from ffplan.run.records import (
    ApfReport,
    ArrivalReport,
    ClearanceReport,
    GoalBranches,
    PathQuality,
    StageTimings,
    SteeringReport,
    TimingReport,
    Versions,
)
from ffplan.run.summary import RunSummary
from ffplan.scenario.limits import joint_limits
from ffplan.scenario.problem import Problem
from ffplan.simulation.certify import ClearanceVerdict
from ffplan.simulation.replay import ReplayResult
from ffplan.trajectory import ArrivalNotConverged, ArrivalResult, TimedTrajectory
from ffplan.versions import versions


def summarize(problem: Problem, solution: Solution, traj: TimedTrajectory,
              replay: ReplayResult, total_s: float) -> RunSummary:
    """The summary.json record of a finished plan (docs/run-directory.md)."""
    chaser, kind = problem.chaser, problem.chaser.kind
    dim = kind.workspace_dim
    ee = replay.ee_position[-1]
    ee_err = end_effector_error_m(problem, ee)
    att_err = attitude_error_deg(problem, kind.coords(replay.att[-1]))
    verdict = clearance_verdict(problem, traj.theta, replay.q, traj.t)
    within = within_limits(problem, traj.theta)
    free = verdict.collision_free
    failures, stage = _plan_and_stage_failures(solution)
    failures += _tolerance_failures(problem, ee_err, att_err, verdict, within)
    timing = timing_report(problem, traj)
    if not timing.within_timing_limits:
        failures.append(TimingLimitsExceeded(timing.max_torque_ratio,
                                              timing.max_joint_velocity_ratio))
    capture = None if problem.capture is None else capture_report(problem, traj, replay)
    if capture is not None:
        failures += capture_failures(problem, capture)
    arrival, steering = solution.record(ArrivalResult), solution.record(SteerResult)
    trees, field = solution.record(TreeRecord), solution.record(FieldRecord)
    goal_joints = steering.goal_joints if steering is not None and steering.success \
        else problem.goal_joints
    d_ab = None if trees is None or math.isnan(trees.d_ab) else float(trees.d_ab)
    uncorrected = (ee_err, att_err) if arrival is None else (
        arrival.uncorrected_end_effector_error_m, arrival.uncorrected_base_attitude_error_deg)
    return RunSummary(
        success=not failures, reason=reason_text(failures + stage),
        planner=problem.scenario.planner.algorithm,
        seed=problem.scenario.planner.seed, n_vertices=problem.scenario.planner.n_vertices,
        d_ab=d_ab, n_ab=int(trees.n_ab) if trees is not None else 0,
        planning_time_s=float(solution.timings.total), total_time_s=float(total_s),
        final_end_effector=_floats(ee[:dim]),
        final_base_attitude=kind.io.to_interface(replay.att[-1]),
        final_end_effector_error_m=ee_err, final_base_attitude_error_deg=att_err,
        max_abs_torque_nm=float(np.max(np.abs(traj.tau))), duration_s=traj.duration,
        collision_free=free, within_joint_limits=within, model_urdf="model.urdf",
        joint_names=list(chaser.joint_names), end_effector_frame=chaser.end_effector_frame,
        goal_end_effector=_floats(problem.goal_ee[:dim]),
        goal_base_attitude=kind.io.to_interface(kind.element(problem.goal_att)),
        goal_joints=_floats(goal_joints), start_joints=_floats(problem.start_joints),
        base=kind.name, system_com=_floats(problem.r_cm), t_connect_s=traj.t_connect,
        tree_sizes=trees.sizes if trees is not None else field.sizes if field is not None
        else [], timings_s=_timings(solution, arrival, steering),
        versions=Versions.from_json(versions(), "versions"),
        uncorrected_end_effector_error_m=uncorrected[0],
        uncorrected_base_attitude_error_deg=uncorrected[1],
        exact_arrival=None if arrival is None else ArrivalReport.from_json(
            {k: v for k, v in arrival.summary().items() if k != "enabled"}, "exact arrival"),
        straight_path_gap_deg=straight_path_gap_deg(
            chaser, problem.start_joints, problem.goal_joints, problem.start_att,
            problem.goal_att),
        steering=_steering(steering),
        apf=None if field is None else ApfReport.from_json(field.to_json(), "apf"),
        clearance=ClearanceReport.from_json(verdict.to_json(), "clearance"),
        path_quality=path_quality(traj.theta, verdict), timing=timing,
        goal_branches=_goal_branches(problem, goal_joints), capture=capture,
    )


def timing_report(problem: Problem, traj: TimedTrajectory) -> TimingReport:
    """summary.json's ``timing``: the timing, the limits, the rows' ratios to them."""
    limits = joint_limits(problem.scenario, problem.chaser)
    out: dict[str, Any] = {"method": traj.timing, **limits.to_json(),
                           **limits.report(traj.dtheta, traj.tau)}
    if traj.report:
        out["toppra"] = traj.report
    return TimingReport.from_json(out, "timing")


def path_quality(theta: Any, verdict: ClearanceVerdict) -> PathQuality:
    """What a plan costs: its joint path against the straight one, and its closest approach.

    ``joint_path_length_rad`` is Σ over the rows of ‖Δθ‖ (2-norm), ``straight_path_length_rad``
    the straight joint path's ‖θ_end − θ_start‖; ``largest_joint_excursion_rad`` the largest
    distance of any joint from the straight path between its start and end values.
    """
    theta = np.asarray(theta, dtype=float)
    length = float(np.sum(np.linalg.norm(np.diff(theta, axis=0), axis=1)))
    straight = float(np.linalg.norm(theta[-1] - theta[0]))
    s = np.linspace(0.0, 1.0, theta.shape[0])[:, None]
    excursion = float(np.max(np.abs(theta - (theta[0] + s * (theta[-1] - theta[0])))))
    minima = list(verdict.obstacles) + ([verdict.self_pairs] if verdict.self_pairs else [])
    closest = min(minima, key=lambda o: o.min_distance_m - o.clearance_m, default=None)
    return PathQuality(joint_path_length_rad=length, straight_path_length_rad=straight,
                       length_ratio=length / straight if straight > 0 else None,
                       largest_joint_excursion_rad=excursion,
                       closest_approach_t_s=closest.t_s if closest is not None else None,
                       closest_approach_pair=closest.pair if closest is not None else None)


def _plan_and_stage_failures(solution: Solution) -> tuple[list[Failure], list[Failure]]:
    """The plan's failures, and a failed arrival stage's (exact arrival's, then its steering's).

    The stage's are listed after the tolerances' and do not fail a plan by themselves
    (docs/run-directory.md, ``reason``).
    """
    stage: list[Failure] = [f for f in solution.failures if isinstance(f, ArrivalNotConverged)]
    steering = solution.record(SteerResult)
    if stage and steering is not None and steering.failure is not None:
        stage.append(steering.failure)
    return [f for f in solution.failures if all(f is not g for g in stage)], stage


def _tolerance_failures(problem: Problem, ee_err: float, att_err: float,
                        verdict: ClearanceVerdict, within: bool) -> list[Failure]:
    tol = problem.tolerances
    failures: list[Failure] = []
    if ee_err > tol.end_effector_m:
        failures.append(EndEffectorOff(ee_err, tol.end_effector_m))
    if att_err > tol.attitude_deg:
        failures.append(AttitudeOff(att_err, tol.attitude_deg))
    if not verdict.collision_free:
        failures.append(ClearancesNotKept(verdict.reason))
    if not within:
        failures.append(JointLimitsLeft())
    return failures


def _timings(solution: Solution, arrival: ArrivalResult | None, steering: SteerResult | None
             ) -> StageTimings:
    t = solution.timings
    return StageTimings(dynamics=t.dynamics, collision=t.collision, nearest_neighbours=t.nearest,
                        tree_growth=t.total,
                        exact_arrival=arrival.time_s if arrival is not None else None,
                        steering=steering.report.get("time_s") if steering is not None else None)


def _goal_branches(problem: Problem, goal_joints: Any) -> GoalBranches | None:
    """summary.json's ``goal_branches`` (end-effector goals), with the branch planned to."""
    found = problem.goal_branches
    return None if found is None else GoalBranches.from_json(
        found.to_json(np.asarray(goal_joints, dtype=float)), "goal branches")


def _steering(steering: SteerResult | None) -> SteeringReport | None:
    """summary.json's ``steering`` (None: the optimiser did not run)."""
    if steering is None:
        return None
    return SteeringReport.from_json(
        {"success": steering.success, "reason": steering.reason, **steering.report},
        "steering")


def _floats(values: Any) -> list[float]:
    return [float(x) for x in values]
