"""From a scenario to a verified plan: the orchestrator of the whole chain.

load the problem → the scenario's planner (the registry) → its path → smoothing → exact
arrival (and the steering optimiser where it does not converge) → time scaling and torques →
replay → the :class:`RunSummary`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from ffplan._types import FloatArray
from ffplan.dynamics.inverse import joint_torques
from ffplan.optimize.steer import SteerResult
from ffplan.planning import PlannedPath, ProgressFn, Solution, TreesDidNotGrow
from ffplan.run.failures import TimeOptimalFailed, TorqueDurationTooLong
from ffplan.run.planners import run_planner, steer_options
from ffplan.run.summarize import summarize
from ffplan.run.summary import RunSummary
from ffplan.run.window import plan_in_window
from ffplan.scenario.fields import MAX_DURATION_S
from ffplan.scenario.limits import joint_limits
from ffplan.scenario.model import Scenario
from ffplan.scenario.preflight import preflight
from ffplan.scenario.problem import Problem, load_problem
from ffplan.simulation.replay import ReplayResult, replay_joint_path
from ffplan.trajectory import (
    ArrivalNotConverged,
    ArrivalResult,
    TimedTrajectory,
    TimingOptions,
    exact_arrival,
    moving_average,
    time_parametrize,
)


@dataclass
class PlanOutcome:
    """A finished plan: the planner's solution, the trajectory, its replay and the summary.

    ``planned`` is the planner's own solution (:func:`finish` takes it); ``solution`` adds
    the records of the stages after it (the exact arrival's, the arrival stage's steering)
    and every failure of the plan.
    """

    problem: Problem
    planned: Solution
    solution: Solution
    trajectory: TimedTrajectory
    replay: ReplayResult
    summary: RunSummary


def plan(scenario: Scenario, progress: ProgressFn | None = None,
         n_threads: int | None = None) -> PlanOutcome:
    """Plan, connect, smooth, time-scale, compute torques and replay a scenario.

    The checks before planning (:func:`~ffplan.scenario.preflight.preflight`: memory, u_rrt,
    control_subset) come first, as they do for ``ffplan plan``.

    Args:
        scenario: what to plan.
        progress: called after each round of tree growth (done, total, d_AB).
        n_threads: threads of the batched calls (None: one, :mod:`ffplan._threads`); the
            outcome is the same, bit for bit, for every count.
    """
    t_total = time.perf_counter()
    preflight(scenario)
    if scenario.capture_window_s is not None:
        def plan_at(candidate: Scenario) -> PlanOutcome:
            problem = load_problem(candidate, n_threads)
            return finish(problem, run_planner(problem, progress), t_total)

        return plan_in_window(scenario, plan_at)
    problem = load_problem(scenario, n_threads)
    return finish(problem, run_planner(problem, progress), t_total)


def _wanted_duration(problem: Problem) -> float | None:
    """``[trajectory] duration``, or a capture's t_c (a still target's is timed as a path)."""
    capture = problem.capture
    return problem.scenario.duration_s if capture is None else capture.t_c


def _duration(problem: Problem, t_path: FloatArray, theta: FloatArray,
              default_rate: float | None) -> float | None:
    """Duration (s) honouring the scenario, the URDF velocity limits and a default peak rate."""
    peak = np.max(np.abs(np.gradient(theta, t_path, axis=0)), axis=0)  # rad/s at nominal
    T0 = float(t_path[-1])
    wanted = _wanted_duration(problem)
    vel = np.asarray(problem.chaser.model.velocityLimit[problem.chaser.nv_base :], dtype=float)
    need = [T0 * float(np.max(peak / vel))] if np.all(vel > 0) and np.all(np.isfinite(vel)) \
        else []
    if wanted is None and problem.scenario.torque_limits is None and default_rate is not None:
        need.append(T0 * float(np.max(peak)) / default_rate)
    if wanted is not None:
        need.append(wanted)
    return max(need) if need else None


def finish(problem: Problem, solution: Solution, t_total: float) -> PlanOutcome:
    """Smooth, correct the arrival, time-scale, compute torques, replay and summarise a path.

    ``path.smooth = False`` skips the moving average, for paths that are already integrated
    trajectories (APF) or optimised (optimize): averaging the point-reflected start of a
    motion that accelerates from rest bends it, and the spline turns that bend into a torque
    spike at t = 0.
    """
    scenario, chaser = problem.scenario, problem.chaser
    planned, path = solution, solution.path
    if not path.grew:
        solution, path = _did_not_grow(problem, solution)
    theta_s = moving_average(path.theta, scenario.planner.smoothing_window) if path.smooth \
        else path.theta
    t_path, t_connect = path.t, path.t_connect
    steered = solution.record(SteerResult)
    duration = _wanted_duration(problem)
    if scenario.planner.exact_arrival and t_connect is not None:  # the gap of T_AB
        arrival = correct_arrival(problem, t_path, theta_s, t_connect)
        solution = solution.with_records(arrival)
        theta_s = arrival.theta_path
        if not arrival.converged:  # the optimiser steers what the trees leave
            from ffplan.optimize.planner import steer_arrival, steered_path

            steered = steer_arrival(problem, theta_s, steer_options(scenario))
            solution = solution.with_records(steered)
            if steered.success:
                t_path, theta_s = steered_path(steered, scenario.sample_dt_s).t, steered.theta
                t_connect = None
                duration = duration if duration is not None else float(path.t[-1])
            else:
                stage = () if steered.failure is None else (steered.failure,)
                solution = solution.failed(ArrivalNotConverged(arrival.reason), *stage)
    if steered is not None and steered.success and duration is None:
        duration = _duration(problem, t_path, theta_s, path.default_peak_rate)
    if path.dtheta is not None and path.ddtheta is not None:  # timed already: a capture
        traj = TimedTrajectory(path.t, path.theta, path.dtheta, path.ddtheta,
                               joint_torques(chaser, path.theta, path.dtheta, path.ddtheta),
                               timing="capture")
    else:
        solution, traj = _timed(problem, solution, t_path, theta_s, duration, t_connect)
    if not traj.duration <= MAX_DURATION_S:  # [limits] torque stretched it
        solution = solution.failed(TorqueDurationTooLong(traj.duration, MAX_DURATION_S))
    kind = chaser.kind
    replay = replay_joint_path(chaser, traj.theta, kind.element(problem.start_att), problem.r_cm)
    if problem.base_goal.free:  # any attitude would do: the goal is the one the plan reaches
        problem = problem.aimed_at(kind.coords(replay.att[-1]))
    summary = summarize(problem, solution, traj, replay, time.perf_counter() - t_total)
    return PlanOutcome(problem, planned, solution, traj, replay, summary)


def _timed(problem: Problem, solution: Solution, t_path: FloatArray, theta: FloatArray,
           duration: float | None, t_connect: float | None
           ) -> tuple[Solution, TimedTrajectory]:
    """The path at the scenario's timing, within its limits (:mod:`ffplan.scenario.limits`).

    A path that TOPP-RA cannot time is written at the uniform timing within the same limits,
    as a failed plan that says why.
    """
    scenario, chaser = problem.scenario, problem.chaser
    limits = joint_limits(scenario, chaser)
    dt = scenario.sample_dt_s
    if scenario.timing == "time-optimal":
        try:
            optimal = TimingOptions(timing="time-optimal", torque_limits=limits.torque_nm,
                                    velocity_limits=limits.velocity, sample_dt=dt)
            return solution, time_parametrize(chaser, t_path, theta, optimal,
                                              t_connect=t_connect)
        except ValueError as err:
            duration = None
            solution = solution.failed(TimeOptimalFailed(str(err)))
    uniform = TimingOptions(duration=duration, torque_limits=limits.timing_torque,
                            velocity_limits=limits.velocity, sample_dt=dt)
    return solution, time_parametrize(chaser, t_path, theta, uniform, t_connect=t_connect)


def _did_not_grow(problem: Problem, solution: Solution) -> tuple[Solution, PlannedPath]:
    """A failed plan of one state, written as a trajectory that stays at the start.

    The trees never grew: every candidate collided or left the joint limits.
    """
    n = problem.chaser.n_joints
    path = solution.path
    theta = np.vstack([np.asarray(path.theta, dtype=float).reshape(-1, n)[:1]] * 2)
    path = replace(path, t=np.array([0.0, problem.scenario.sample_dt_s]), theta=theta,
                   t_connect=None, smooth=False)
    return replace(solution, failures=(TreesDidNotGrow(),), path=path), path


def correct_arrival(problem: Problem, t_path: FloatArray, theta_path: FloatArray,
                    t_connect: float | None) -> ArrivalResult:
    """The exact-arrival correction of a smoothed joint path (see trajectory.exact_arrival)."""
    return exact_arrival(problem, t_path, theta_path, sample_dt=problem.scenario.sample_dt_s,
                         t_connect=t_connect)
