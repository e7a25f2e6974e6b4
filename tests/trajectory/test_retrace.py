"""Retracing tree paths (Alg. 1 l. 20–23) on a small bi-RRT of the paper's planar chaser.

A tree stores for every vertex only its parent and the control of the edge; retracing
re-propagates those controls and must land on the stored states, in the tree's own time
direction (tree A forward from x(0), tree B backward from x(t_f)). The dense paths are then
states of a motion in forward time: joint and attitude increments match the stored velocities.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tests.planning.toy import trees

from ffplan.planning import BiRRTOptions, BiRRTPlanner, Solution
from ffplan.planning.retrace import connect_trees, connected_path, dense_edges
from ffplan.planning.tree import Tree
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import Problem, load_problem

PAPER = Path(__file__).resolve().parents[2] / "models" / "scenarios" / "paper_planar.toml"
TOL = 1e-12


@pytest.fixture(scope="module")
def grown() -> tuple[Problem, Solution]:
    problem = load_problem(load_scenario(PAPER), n_threads=1)
    res = BiRRTPlanner(BiRRTOptions(n_vertices=300, batch_size=16, seed=2)).solve(
        problem)
    assert res.success
    return problem, res


def _ends(tree: Tree, count: int = 25) -> list[int]:
    """The deepest vertices (longest paths) and some others, spread over the tree."""
    depth = np.array([len(tree.path_to_root(i)) for i in range(tree.size)])
    deepest = np.argsort(depth)[::-1][:count].tolist()
    spread = np.linspace(1, tree.size - 1, count).astype(int).tolist()
    return sorted(set(deepest + spread))


@pytest.mark.parametrize("which", [0, 1], ids=["tree A", "tree B"])
def test_dense_edges_pass_through_the_stored_vertices(grown, which: int) -> None:
    problem, res = grown
    system, tree = problem.system, trees(res).trees[which]
    k = system.options.k_rk
    assert tree.direction == (1 if which == 0 else -1)
    assert max(len(tree.path_to_root(i)) for i in range(tree.size)) >= 10  # real depth
    for end in _ends(tree):
        path = tree.path_to_root(end)[::-1]
        assert path[0] == 0
        dense = dense_edges(system, tree, path)
        assert dense.shape == ((len(path) - 1) * k + 1, system.dim)
        np.testing.assert_allclose(dense[::k], tree.states[path], rtol=0, atol=TOL)
        # between vertices the states move (a retrace holding still would pass the line above
        # only at the vertices)
        if len(path) > 1:
            assert np.all(np.linalg.norm(np.diff(dense, axis=0), axis=1) > 0.0)


@pytest.mark.parametrize("which", [0, 1], ids=["tree A", "tree B"])
def test_controls_chained_from_the_root_reproduce_the_vertices(grown, which: int) -> None:
    """Edge by edge from the root alone (no stored intermediate state), the stored controls
    rebuild the path; the opposite time direction does not."""
    problem, res = grown
    system, tree = problem.system, trees(res).trees[which]
    direction = np.array([float(tree.direction)])
    end = int(np.argmax([len(tree.path_to_root(i)) for i in range(tree.size)]))  # deepest
    path = tree.path_to_root(end)[::-1]
    x = tree.states[0]
    np.testing.assert_array_equal(x, problem.start_state if which == 0 else problem.goal_state)
    for child in path[1:]:
        control = tree.controls[child][None, None, :]
        assert set(np.abs(control).ravel().tolist()) == {1.0}  # bang-bang signs
        wrong, _ = system.propagate(x[None], -direction, control)
        out, _ = system.propagate(x[None], direction, control)
        x = out[0, 0]
        np.testing.assert_allclose(x, tree.states[child], rtol=0, atol=TOL)
        assert not np.allclose(wrong[0, 0], tree.states[child], atol=1e-6)


def _assert_forward_in_time(system, states: np.ndarray) -> None:
    """Successive states t_RK apart in forward time: increments of θ and ψ follow the stored
    velocities (trapezoid rule, exact but for the kinks of the bang-bang switches, ~t²·Δθ̈/8).
    A path in reverse order would be off by twice the step, one with another spacing by the
    step itself."""
    dt = system.options.t_rk_s
    n = system.n
    v = system.velocity(states)
    pos = np.concatenate([system.theta(states), system.attitude(states)], axis=1)
    rate = np.concatenate([v[:, system.nv - n :], v[:, 2:3]], axis=1)  # θ̇, ψ̇ (planar)
    step = np.diff(pos, axis=0)
    trapezoid = 0.5 * dt * (rate[1:] + rate[:-1])
    scale = np.max(np.abs(trapezoid))
    assert scale > 1e-4  # the path moves
    assert np.max(np.abs(step - trapezoid)) < 0.1 * scale


def test_connected_paths_run_forward_in_time_from_start_to_goal(grown) -> None:
    problem, res = grown
    system = problem.system
    tree_a, tree_b = trees(res).trees
    ia, ib = trees(res).pair
    t_a, t_b, i_connect = connect_trees(system, tree_a, tree_b, ia, ib)
    assert i_connect == len(t_a) - 1
    np.testing.assert_allclose(t_a[0], problem.start_state, rtol=0, atol=TOL)
    np.testing.assert_allclose(t_a[-1], tree_a.states[ia], rtol=0, atol=TOL)
    np.testing.assert_allclose(t_b[0], tree_b.states[ib], rtol=0, atol=TOL)
    np.testing.assert_allclose(t_b[-1], problem.goal_state, rtol=0, atol=TOL)
    k = system.options.k_rk
    assert len(t_a) == (len(tree_a.path_to_root(ia)) - 1) * k + 1
    assert len(t_b) == (len(tree_b.path_to_root(ib)) - 1) * k + 1
    for states in (t_a, t_b):
        if len(states) > 2:
            _assert_forward_in_time(system, states)
    # start and goal are at rest
    assert np.allclose(system.velocity(t_a[0]), 0.0) and np.allclose(system.velocity(t_b[-1]), 0.0)


def test_joint_path_shifts_tree_b_onto_the_connection_point(grown) -> None:
    problem, res = grown
    system = problem.system
    ia, ib = trees(res).pair
    jp = connected_path(system, *trees(res).trees, ia, ib, system.theta)
    t_a, t_b, i_c = connect_trees(system, *trees(res).trees, ia, ib)
    th_a, th_b = system.theta(t_a), system.theta(t_b)
    shift = th_a[-1] - th_b[0]
    np.testing.assert_allclose(jp.shift, shift, rtol=0, atol=TOL)
    assert jp.theta.shape == (len(t_a) + len(t_b) - 1, system.n)
    np.testing.assert_allclose(jp.theta[: i_c + 1], th_a, rtol=0, atol=TOL)
    np.testing.assert_allclose(jp.theta[i_c:], th_b + shift, rtol=0, atol=TOL)
    np.testing.assert_allclose(jp.theta[0], problem.start_joints, rtol=0, atol=TOL)
    np.testing.assert_allclose(jp.theta[-1], problem.goal_joints + shift, rtol=0, atol=TOL)
    dt = system.options.t_rk_s
    np.testing.assert_allclose(np.diff(jp.t), dt, rtol=1e-12)
    assert jp.t[0] == 0.0 and jp.t_connect == pytest.approx(i_c * dt, rel=1e-12)
