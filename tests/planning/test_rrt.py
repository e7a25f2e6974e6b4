"""The one-directional RRT baseline (``RRTPlanner``) on the toy double integrator."""

from __future__ import annotations

import numpy as np
import pytest
from tests.planning.toy import DoubleIntegrator, trees

from ffplan.planning import RRTOptions, RRTPlanner, ScoreFn, Solution
from ffplan.planning.planner import StateProblem

START = np.array([0.1, 0.5, 0.0, 0.0])
TARGET = np.array([0.9, 0.5])  # behind the obstacle (x 0.4–0.6, y 0.2–0.8)



def _grow(system: DoubleIntegrator, score: ScoreFn, **options: int) -> Solution:
    return RRTPlanner(RRTOptions(**options)).solve(StateProblem(START, system,
                                                                   goal_score=score))

def _to_target(states: np.ndarray) -> np.ndarray:
    return np.linalg.norm(states[:, :2] - TARGET, axis=1)


@pytest.mark.parametrize("batch", [1, 16])
def test_tree_grows_to_size_with_parents_first_and_valid_edges(batch: int) -> None:
    system = DoubleIntegrator()
    n = 400
    sizes: list[int] = []
    res = RRTPlanner(RRTOptions(n_vertices=n, seed=4, batch_size=batch)).solve(
        StateProblem(START, system, goal_score=_to_target),
        lambda size, target, best: sizes.append(size))
    assert res.success and res.reason == ""
    (tree,) = trees(res).trees
    assert tree.size == n and trees(res).n_ab == n  # exactly the requested size, never more
    assert tree.direction == 1
    assert sizes == sorted(sizes) and sizes[-1] == n
    np.testing.assert_array_equal(tree.states[0], START)
    parents = tree.parents[:n]
    assert parents[0] == -1
    assert np.all((parents[1:] >= 0) & (parents[1:] < np.arange(1, n)))
    assert np.all(system.is_valid(tree.states[1:]))
    # every vertex is its parent propagated forward in time under the stored control
    child = np.arange(1, n)
    out, _ = system.propagate(tree.states[parents[1:]], np.ones(n - 1),
                              tree.controls[child][:, None, :])
    np.testing.assert_array_equal(out[:, 0], tree.states[child])
    # no vertex was expanded twice with the same control
    edges = {(int(p), tree.controls[c].tobytes()) for p, c in zip(parents[1:], child,
                                                                   strict=True)}
    assert len(edges) == n - 1


@pytest.mark.parametrize("score", [_to_target, lambda s: -s[:, 1], lambda s: s[:, 0] + s[:, 1]],
                         ids=["to target", "highest", "lower left"])
def test_best_vertex_minimises_the_score(score) -> None:
    system = DoubleIntegrator()
    res = _grow(system, score, n_vertices=300, seed=2)
    (tree,) = trees(res).trees
    values = score(tree.states)
    best, other = trees(res).pair
    assert other == -1
    assert values[best] == values.min() and trees(res).d_ab == values.min()
    assert trees(res).d_ab < values[0]  # the tree found something better than its root


def test_the_tree_explores_around_the_obstacle() -> None:
    system = DoubleIntegrator()
    res = _grow(system, _to_target, n_vertices=1500, seed=3)
    best = trees(res).trees[0].states[trees(res).pair[0]]
    assert best[0] > 0.6  # past the obstacle
    assert trees(res).d_ab < 0.1


def test_same_seed_same_tree_different_seed_different_tree() -> None:
    system = DoubleIntegrator()
    r1, r2, r3 = (_grow(system, _to_target, n_vertices=250, seed=s) for s in (7, 7, 8))
    a1, a2, a3 = (trees(r).trees[0].arrays() for r in (r1, r2, r3))
    for key in ("states", "parents", "controls"):
        assert a1[key].tobytes() == a2[key].tobytes()
    assert trees(r1).pair == trees(r2).pair and trees(r1).d_ab == trees(r2).d_ab
    assert not np.array_equal(a1["states"], a3["states"])


def test_a_tree_that_cannot_grow_fails_with_a_reason() -> None:
    system = DoubleIntegrator(obstacle=((0.0, 1.0), (0.0, 1.0)))  # every extension collides
    n = 50
    res = _grow(system, _to_target, n_vertices=n, seed=1, batch_size=8, max_iterations_factor=3)
    assert not res.success
    assert "stopped growing at 1 vertices" in res.reason
    assert trees(res).trees[0].size == 1 and trees(res).pair == (0, -1)
    assert 3 * n <= res.iterations < 3 * n + 8  # gives up after the round passing the cap
