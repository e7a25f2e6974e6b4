"""Building a plan's :class:`RunSummary` from its parts, once, when the plan is finished."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ffplan.optimize.gap import straight_path_gap_deg
from ffplan.optimize.steer import SteerResult
from ffplan.planning import PlannerResult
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
from ffplan.trajectory import ArrivalResult, TimedTrajectory
from ffplan.versions import versions

#: the reason exact arrival gives when it does not converge (an arrival stage may take over)
_ARRIVAL_FAILED = "exact arrival did not converge"


@dataclass(frozen=True)
class Stages:
    """What ran after the planner: the exact-arrival correction and the steering optimiser."""

    arrival: ArrivalResult | None = None
    steering: SteerResult | None = None
    apf: dict[str, Any] | None = None


def summarize(problem: Problem, result: PlannerResult, traj: TimedTrajectory,
              replay: ReplayResult, total_s: float, stages: Stages) -> RunSummary:
    """The summary.json record of a finished plan (docs/run-directory.md)."""
    chaser, kind = problem.chaser, problem.chaser.kind
    dim = kind.workspace_dim
    ee = replay.ee_position[-1]
    ee_err = end_effector_error_m(problem, ee)
    att_err = attitude_error_deg(problem, kind.coords(replay.att[-1]))
    verdict = clearance_verdict(problem, traj.theta, replay.q, traj.t)
    within = within_limits(problem, traj.theta)
    free = verdict.collision_free
    reasons = _tolerance_reasons(problem, result, ee_err, att_err, verdict, within)
    timing = timing_report(problem, traj)
    if not timing.within_timing_limits:
        reasons.append("the trajectory exceeds the joint limits its timing keeps "
                       f"(max_torque_ratio {timing.max_torque_ratio}, "
                       f"max_joint_velocity_ratio {timing.max_joint_velocity_ratio})")
    success = not reasons
    arrival, steering = stages.arrival, stages.steering
    if arrival is not None and not arrival.converged and arrival.reason:
        reasons.append(arrival.reason)
    goal_joints = problem.goal_joints
    if steering is not None and steering.success:
        goal_joints = steering.goal_joints
        # the arrival stage took over: a failed exact arrival no longer applies
        reasons = [r for r in "; ".join(reasons).split("; ")
                   if r and not r.startswith(_ARRIVAL_FAILED)]
        success = not reasons
    elif steering is not None and steering.reason and steering.reason not in "; ".join(reasons):
        reasons.append(steering.reason)
    d_ab = None if result.d_ab is None or math.isnan(result.d_ab) else float(result.d_ab)
    uncorrected = (ee_err, att_err) if arrival is None else (
        arrival.uncorrected_end_effector_error_m, arrival.uncorrected_base_attitude_error_deg)
    return RunSummary(
        success=success, reason="; ".join(reasons), planner=problem.scenario.planner.algorithm,
        seed=problem.scenario.planner.seed, n_vertices=problem.scenario.planner.n_vertices,
        d_ab=d_ab, n_ab=int(result.n_ab),
        planning_time_s=float(result.timings.total), total_time_s=float(total_s),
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
        tree_sizes=tree_sizes(result), timings_s=_timings(result, stages),
        versions=Versions.from_json(versions(), "versions"), exact_arrival=_arrival(arrival),
        uncorrected_end_effector_error_m=uncorrected[0],
        uncorrected_base_attitude_error_deg=uncorrected[1],
        straight_path_gap_deg=straight_path_gap_deg(
            chaser, problem.start_joints, problem.goal_joints, problem.start_att,
            problem.goal_att),
        steering=_steering(steering), apf=_apf(stages.apf),
        clearance=ClearanceReport.from_json(verdict.to_json(), "clearance"),
        path_quality=path_quality(traj.theta, verdict), timing=timing,
        goal_branches=_goal_branches(problem, goal_joints),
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


def tree_sizes(result: PlannerResult) -> list[int]:
    """Vertices of each tree; a planner's motion counts as a one-branch tree of its states."""
    if result.trees:
        return [t.size for t in result.trees]
    return [int(result.path.states.shape[0])] if result.path is not None else []


def _tolerance_reasons(problem: Problem, result: PlannerResult, ee_err: float, att_err: float,
                       verdict: ClearanceVerdict, within: bool) -> list[str]:
    sc = problem.scenario
    reasons = [] if result.success else [result.reason]
    if ee_err > sc.tol_end_effector_m:
        reasons.append(f"end-effector error {ee_err:.4g} m exceeds the tolerance "
                       f"{sc.tol_end_effector_m} m")
    if att_err > sc.tol_attitude_deg:
        reasons.append(f"base attitude error {att_err:.4g}° exceeds the tolerance "
                       f"{sc.tol_attitude_deg}°")
    if not verdict.collision_free:
        reasons.append(f"the trajectory does not keep its clearances: {verdict.reason}")
    if not within:
        reasons.append("the smoothed trajectory leaves the joint limits")
    return reasons


def _timings(result: PlannerResult, stages: Stages) -> StageTimings:
    t = result.timings
    return StageTimings(
        dynamics=t.dynamics, collision=t.collision, nearest_neighbours=t.nearest,
        tree_growth=t.total,
        exact_arrival=None if stages.arrival is None else stages.arrival.time_s,
        steering=None if stages.steering is None else stages.steering.report["time_s"])


def _goal_branches(problem: Problem, goal_joints: Any) -> GoalBranches | None:
    """summary.json's ``goal_branches`` (end-effector goals), with the branch planned to."""
    found = problem.goal_branches
    return None if found is None else GoalBranches.from_json(
        found.to_json(np.asarray(goal_joints, dtype=float)), "goal branches")


def _arrival(arrival: ArrivalResult | None) -> ArrivalReport | None:
    """summary.json's ``exact_arrival`` (None: the correction did not run)."""
    if arrival is None:
        return None
    report = {k: v for k, v in arrival.summary().items() if k != "enabled"}
    return ArrivalReport.from_json(report, "exact arrival")


def _apf(report: dict[str, Any] | None) -> ApfReport | None:
    """summary.json's ``apf`` (None: not an APF run)."""
    return None if report is None else ApfReport.from_json(report, "apf")


def _steering(steering: SteerResult | None) -> SteeringReport | None:
    """summary.json's ``steering`` (None: the optimiser did not run)."""
    if steering is None:
        return None
    return SteeringReport.from_json(
        {"success": steering.success, "reason": steering.reason, **steering.report},
        "steering")


def _floats(values: Any) -> list[float]:
    return [float(x) for x in values]
