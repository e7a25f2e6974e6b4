"""The scenario's planner, made from the registry with its options, and its solution.

Every planner solves the same :class:`~ffplan.task.Task` (the scenario's problem is one)
through :meth:`~ffplan.planning.Planner.solve` and returns a
:class:`~ffplan.planning.Solution` whose path the trajectory stage takes: two connected trees
(birrt), one tree whose best vertex ends the path (rrt), a motion (apf), or a steered path
(optimize).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ffplan.optimize.planner import OptimizeOptions
from ffplan.optimize.steer import SteerOptions
from ffplan.planning import APFOptions, ProgressFn, RRTOptions, Solution, make
from ffplan.scenario.model import Scenario
from ffplan.scenario.problem import Problem


def steer_options(scenario: Scenario) -> SteerOptions:
    """The optimiser's settings from the scenario (the output sample spacing)."""
    return SteerOptions(sample_dt_s=scenario.sample_dt_s)


def optimize_options(scenario: Scenario) -> OptimizeOptions:
    """The ``optimize`` planner's settings from the scenario."""
    p = scenario.planner
    return OptimizeOptions(seed=p.seed, tree=p.tree, smoothing_window=p.smoothing_window,
                           steer=steer_options(scenario))


#: each built-in planner's options, from the scenario (others get their defaults)
PLANNER_OPTIONS: dict[str, Callable[[Scenario], Any]] = {
    "birrt": lambda sc: sc.planner.tree,
    "rrt": lambda sc: RRTOptions(n_vertices=sc.planner.rrt_n_vertices or sc.planner.n_vertices,
                                 batch_size=sc.planner.tree.batch_size, seed=sc.planner.seed,
                                 max_iterations_factor=sc.planner.tree.max_iterations_factor),
    "apf": lambda sc: APFOptions(dt_s=sc.planner.system.t_rk_s, seed=sc.planner.seed),
    "optimize": optimize_options,
}


def run_planner(problem: Problem, progress: ProgressFn | None) -> Solution:
    """Solve the problem with the scenario's planner."""
    settings = problem.scenario.planner
    options = PLANNER_OPTIONS.get(settings.algorithm, lambda sc: None)(problem.scenario)
    return make(settings.algorithm, options).solve(problem, progress)


