"""One interface for the planners: ``solve(problem, progress)`` on the toy systems."""

from __future__ import annotations

import numpy as np
import pytest
from tests.planning.test_apf import PointRobot
from tests.planning.toy import GOAL, START, DoubleIntegrator

from ffplan.planning import (
    APFOptions,
    APFPlanner,
    BiRRTOptions,
    BiRRTPlanner,
    PlanningProblem,
    RRTOptions,
    RRTPlanner,
)
from ffplan.planning.apf import plan_apf


def _to_goal(states: np.ndarray) -> np.ndarray:
    return np.linalg.norm(states[:, :2] - GOAL[:2], axis=1)


def _same_trees(r1, r2) -> bool:
    return len(r1.trees) == len(r2.trees) and all(
        np.array_equal(a.arrays()[k], b.arrays()[k])
        for a, b in zip(r1.trees, r2.trees, strict=True) for k in a.arrays())


def test_birrt_solve_is_reproducible_and_reports_progress() -> None:
    system = DoubleIntegrator()
    opts = BiRRTOptions(n_vertices=200, batch_size=8, seed=3)
    calls: list[tuple[int, int, float]] = []
    new = BiRRTPlanner(opts).solve(PlanningProblem(START, system, goal=GOAL),
                                   lambda *a: calls.append(a))
    again = BiRRTPlanner(opts).solve(PlanningProblem(START, system, goal=GOAL))
    assert _same_trees(new, again) and new.pair == again.pair and new.d_ab == again.d_ab
    assert new.path is None and new.d_ab is not None and len(new.trees) == 2
    assert calls and calls[-1][:2] == (400, 400)


def test_rrt_solve_ends_at_its_best_vertex() -> None:
    system = DoubleIntegrator()
    new = RRTPlanner(RRTOptions(n_vertices=150, seed=5)).solve(
        PlanningProblem(START, system, goal_score=_to_goal))
    best = int(np.argmin(_to_goal(new.trees[0].states)))
    assert new.pair == (best, -1) and new.d_ab == _to_goal(new.trees[0].states)[best]
    assert new.trees[0].size == 150


def test_apf_gives_its_path_and_no_trees() -> None:
    robot = PointRobot()
    x0 = np.array([0.0, 0.3, 0.0, 0.0])
    target = np.array([1.0, 0.0])
    o = APFOptions(seed=2, max_time_s=30.0)
    res = APFPlanner(o).solve(PlanningProblem(x0, workspace=robot, target_position=target))
    apf = plan_apf(robot, x0, target, o)
    assert res.trees == [] and res.pair == (-1, -1) and res.d_ab is None and res.n_ab == 0
    assert res.success == apf.success and res.iterations == apf.simulated_steps
    assert res.path is not None
    np.testing.assert_array_equal(res.path.states, apf.states)
    np.testing.assert_array_equal(res.path.t_s, apf.t)
    np.testing.assert_array_equal(res.path.controls, apf.torques)
    assert res.report["escapes"] == apf.escapes
    assert res.report["planner_end_effector_error_m"] == apf.final_error_m


@pytest.mark.parametrize(("planner", "missing"), [
    (BiRRTPlanner(), "goal"), (RRTPlanner(), "goal_score"), (APFPlanner(), "workspace")])
def test_a_missing_problem_field_is_named(planner, missing: str) -> None:
    problem = PlanningProblem(START, DoubleIntegrator())
    with pytest.raises(ValueError, match=f"PlanningProblem.{missing}"):
        planner.solve(problem)
