"""One interface for the planners: ``solve(problem, progress)`` on the toy systems."""

from __future__ import annotations

import numpy as np
import pytest
from tests.planning.test_apf import PointRobot
from tests.planning.toy import GOAL, START, DoubleIntegrator, trees

from ffplan.planning import (
    APFOptions,
    APFPlanner,
    BiRRTOptions,
    BiRRTPlanner,
    RRTOptions,
    RRTPlanner,
)
from ffplan.planning.apf import plan_apf
from ffplan.planning.planner import FieldRecord, StateProblem, TreeRecord


def _to_goal(states: np.ndarray) -> np.ndarray:
    return np.linalg.norm(states[:, :2] - GOAL[:2], axis=1)


def _same_trees(r1, r2) -> bool:
    return len(trees(r1).trees) == len(trees(r2).trees) and all(
        np.array_equal(a.arrays()[k], b.arrays()[k])
        for a, b in zip(trees(r1).trees, trees(r2).trees, strict=True) for k in a.arrays())


def test_birrt_solve_is_reproducible_and_reports_progress() -> None:
    system = DoubleIntegrator()
    opts = BiRRTOptions(n_vertices=200, batch_size=8, seed=3)
    calls: list[tuple[int, int, float]] = []
    new = BiRRTPlanner(opts).solve(StateProblem(START, system, goal_state=GOAL),
                                   lambda *a: calls.append(a))
    again = BiRRTPlanner(opts).solve(StateProblem(START, system, goal_state=GOAL))
    assert _same_trees(new, again)
    assert (trees(new).pair, trees(new).d_ab) == (trees(again).pair, trees(again).d_ab)
    assert len(trees(new).trees) == 2 and new.path.t_connect is not None  # T_AB, connected
    np.testing.assert_array_equal(new.path.theta, again.path.theta)
    assert calls and calls[-1][:2] == (400, 400)


def test_rrt_solve_ends_at_its_best_vertex() -> None:
    system = DoubleIntegrator()
    new = RRTPlanner(RRTOptions(n_vertices=150, seed=5)).solve(
        StateProblem(START, system, goal_score=_to_goal))
    record = trees(new)
    best = int(np.argmin(_to_goal(record.trees[0].states)))
    assert record.pair == (best, -1) and record.d_ab == _to_goal(record.trees[0].states)[best]
    assert record.trees[0].size == 150
    np.testing.assert_array_equal(new.path.theta[-1], record.trees[0].states[best])


def test_apf_gives_its_path_and_no_trees() -> None:
    robot = PointRobot()
    x0 = np.array([0.0, 0.3, 0.0, 0.0])
    target = np.array([1.0, 0.0])
    o = APFOptions(seed=2, max_time_s=30.0)
    res = APFPlanner(o).solve(StateProblem(x0, workspace=robot, target_position=target))
    apf = plan_apf(robot, x0, target, o)
    assert res.record(TreeRecord) is None
    assert res.success == apf.success and res.iterations == apf.simulated_steps
    field = res.record(FieldRecord)
    assert field is not None and not res.path.smooth
    np.testing.assert_array_equal(field.states, apf.states)
    np.testing.assert_array_equal(res.path.t, apf.t)
    np.testing.assert_array_equal(res.path.theta, robot.theta(apf.states))
    np.testing.assert_array_equal(field.controls, apf.torques)
    assert field.escapes == apf.escapes
    assert field.planner_end_effector_error_m == apf.final_error_m


@pytest.mark.parametrize(("planner", "missing"), [
    (BiRRTPlanner(), "goal_state"), (RRTPlanner(), "goal_score"), (APFPlanner(), "workspace")])
def test_a_missing_problem_field_is_named(planner, missing: str) -> None:
    problem = StateProblem(START, DoubleIntegrator())
    with pytest.raises(ValueError, match=f"needs the problem's {missing}"):
        planner.solve(problem)
