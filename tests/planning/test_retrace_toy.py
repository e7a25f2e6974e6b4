"""Retracing through a recording propagator (ffplan.planning.retrace) on the toy system."""

from __future__ import annotations

import numpy as np
from tests.planning.toy import GOAL, START, DoubleIntegrator, trees

from ffplan.planning import (
    BiRRTOptions,
    BiRRTPlanner,
    branch_path,
    connect_trees,
    connected_path,
    dense_edges,
)
from ffplan.planning.planner import StateProblem


def _positions(states: np.ndarray) -> np.ndarray:
    return states[..., :2]


def _grown():
    system = DoubleIntegrator()
    res = BiRRTPlanner(BiRRTOptions(n_vertices=300, batch_size=8, seed=3)).solve(
        StateProblem(START, system, goal_state=GOAL))
    return system, res


def test_recorded_edges_pass_through_the_vertices_in_each_time_direction() -> None:
    system, res = _grown()
    for tree in trees(res).trees:
        end = int(np.argmax([len(tree.path_to_root(i)) for i in range(tree.size)]))
        path = tree.path_to_root(end)[::-1]
        assert len(path) > 5
        dense = dense_edges(system, tree, path)
        assert dense.shape == ((len(path) - 1) * system.steps + 1, system.dim)
        np.testing.assert_array_equal(dense[:: system.steps], tree.states[path])
        # the recorded last step is the propagated candidate, bit for bit
        c = tree.controls[path[1:]][:, None, :]
        cand, _ = system.propagate(tree.states[path[:-1]], np.full(len(path) - 1,
                                   float(tree.direction)), c)
        np.testing.assert_array_equal(cand[:, 0], tree.states[path[1:]])


def test_connected_path_runs_from_start_to_the_shifted_goal() -> None:
    system, res = _grown()
    ia, ib = trees(res).pair
    t_a, t_b, i_c = connect_trees(system, *trees(res).trees, ia, ib)
    np.testing.assert_array_equal(t_a[0], START)
    np.testing.assert_array_equal(t_b[-1], GOAL)
    jp = connected_path(system, *trees(res).trees, ia, ib, _positions)
    shift = t_a[-1, :2] - t_b[0, :2]
    np.testing.assert_array_equal(jp.shift, shift)
    np.testing.assert_allclose(jp.theta[-1], GOAL[:2] + shift, rtol=0, atol=1e-15)
    assert jp.t_connect == i_c * system.dt
    np.testing.assert_allclose(np.diff(jp.t), system.record_step_s, rtol=1e-12)


def test_branch_path_ends_at_the_vertex() -> None:
    system, res = _grown()
    tree = trees(res).trees[0]
    jp = branch_path(system, tree, tree.size - 1, _positions)
    np.testing.assert_array_equal(jp.theta[0], START[:2])
    np.testing.assert_array_equal(jp.theta[-1], tree.states[tree.size - 1, :2])
    assert jp.t_connect is None and jp.shift is None
