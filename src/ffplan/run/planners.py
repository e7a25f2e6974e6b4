"""The scenario's planner, made from the registry, and the joint path it leaves.

Every planner solves the same :class:`~ffplan.planning.PlanningProblem` (each reads the fields
it needs) through :meth:`~ffplan.planning.Planner.solve`; what differs is what it leaves: two
connected trees (birrt), one tree whose best vertex ends the path (rrt), a motion (apf), or
a steered path (optimize).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ffplan._types import FloatArray
from ffplan.dynamics.workspace import ChaserWorkspace
from ffplan.optimize.planner import OptimizeResult
from ffplan.optimize.steer import SteerResult
from ffplan.planning import (
    APFOptions,
    PlannerResult,
    PlanningProblem,
    ProgressFn,
    RRTOptions,
    branch_path,
    connected_path,
    make,
)
from ffplan.scenario.problem import Problem
from ffplan.scenario.settings import PlannerSettings

#: joint rate (rad/s) of an optimised path when the scenario sets no duration or torque limits
DEFAULT_PEAK_JOINT_RATE = 0.1

#: each built-in planner's options, from the scenario's settings (others get their defaults)
PLANNER_OPTIONS: dict[str, Callable[[PlannerSettings], Any]] = {
    "birrt": lambda p: p.tree,
    "rrt": lambda p: RRTOptions(n_vertices=p.rrt_n_vertices or p.n_vertices,
                                batch_size=p.tree.batch_size, seed=p.seed,
                                max_iterations_factor=p.tree.max_iterations_factor),
    "apf": lambda p: APFOptions(dt_s=p.system.t_rk_s, seed=p.seed),
}


@dataclass(frozen=True)
class PlannedPath:
    """What a planner leaves for the trajectory stage: a joint path and its nominal timing.

    Attributes:
        t: nominal sample times (s).
        theta: joint samples (N, n), rad.
        t_connect: time of the connection of two trees (exact arrival corrects it); None.
        smooth: average the path (tree paths) or keep it (integrated or optimised paths).
        steering: the optimiser's result, when the path is an optimised one.
        default_peak_rate: the peak joint rate (rad/s) to time the path at when the scenario
            gives no duration or torque limits (None: the path's own timing).
        apf: the potential field's report for summary.json.
    """

    t: FloatArray
    theta: FloatArray
    t_connect: float | None = None
    smooth: bool = True
    steering: SteerResult | None = None
    default_peak_rate: float | None = None
    apf: dict[str, Any] | None = None


def steered_timing(problem: Problem, steered: SteerResult) -> tuple[FloatArray, FloatArray]:
    """(nominal sample times, path) of a steered path: the output samples at sample_dt."""
    dt = problem.scenario.sample_dt_s
    return steered.u * (dt * (steered.u.size - 1)), steered.theta


def planning_problem(problem: Problem) -> PlanningProblem:
    """The planners' problem: the system, start and goal, the end-effector target and score."""
    system = problem.system

    def end_effector_distance(states: FloatArray) -> FloatArray:
        return np.linalg.norm(system.end_effector_positions(states) - problem.goal_ee, axis=1)

    dim = problem.chaser.kind.workspace_dim
    return PlanningProblem(problem.x_start, system, goal=problem.x_goal,
                           goal_score=end_effector_distance, workspace=ChaserWorkspace(system),
                           target_position=problem.goal_ee[:dim], context=problem)


def run_planner(problem: Problem, progress: ProgressFn | None
                ) -> tuple[PlannerResult, PlannedPath]:
    """Solve the problem with the scenario's planner; its result and the path it leaves."""
    settings = problem.scenario.planner
    options = PLANNER_OPTIONS.get(settings.algorithm, lambda p: None)(settings)
    result = make(settings.algorithm, options).solve(planning_problem(problem), progress)
    return result, planned_path(problem, result)


def planned_path(problem: Problem, result: PlannerResult) -> PlannedPath:
    """The joint path a result leaves, by what it holds."""
    system = problem.system
    if isinstance(result, OptimizeResult) and result.steering is not None:
        return PlannedPath(*steered_timing(problem, result.steering), smooth=False,
                           steering=result.steering, default_peak_rate=DEFAULT_PEAK_JOINT_RATE)
    if result.path is not None:  # a motion integrated by the planner
        return PlannedPath(result.path.t_s, system.theta(result.path.states), smooth=False,
                           apf=result.report or None)
    if len(result.trees) == 2:
        path = connected_path(system, result.trees[0], result.trees[1], *result.pair,
                              system.theta)
        return PlannedPath(path.t, path.theta, path.t_connect)
    if len(result.trees) == 1:
        path = branch_path(system, result.trees[0], result.pair[0], system.theta)
        return PlannedPath(path.t, path.theta)
    return PlannedPath(np.zeros(1), problem.start_joints[None, :])  # nothing planned
