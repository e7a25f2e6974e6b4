"""A planner whose trees never grew gives a failed plan (exit 1 material), not a crash."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ffplan.planning import PlannedPath, Solution, Timings, TreeRecord, connected_path
from ffplan.planning.tree import Tree
from ffplan.run.plan import finish
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import load_problem

SCENARIOS = Path(__file__).resolve().parents[1] / "models" / "scenarios"


def test_a_path_of_one_state_is_a_failed_plan_that_stays_at_the_start():
    sc = load_scenario(SCENARIOS / "paper_planar.toml").with_overrides(n_vertices=10)
    problem = load_problem(sc)
    tree = Tree(problem.system, problem.start_state, +1, problem.system.n)
    path = connected_path(problem.system, tree, tree, 0, 0, problem.system.theta)
    assert path.theta.shape[0] == 1  # both trees are their roots: a path of one state
    solution = Solution(PlannedPath(path.t, path.theta, path.t_connect), (), 0, Timings(),
                        (TreeRecord([tree, tree], (0, 0), 0.0, 1),))
    out = finish(problem, solution, time.perf_counter())
    s = out.summary
    assert not s.success
    assert "the trees did not grow" in s.reason
    assert np.allclose(out.trajectory.theta, problem.start_joints)
    assert s.final_end_effector_error_m > 0.4  # still at the start, 0.5 m from the goal
