import numpy as np
import pytest
from tests.planning.toy import DoubleIntegrator, trees

from ffplan.planning import BiRRTOptions, BiRRTPlanner, Solution
from ffplan.planning.planner import StateProblem


@pytest.mark.parametrize("batch", [1, 8])
def test_toy_trees_meet_around_the_obstacle(batch):
    system = DoubleIntegrator()
    start = np.array([0.1, 0.5, 0.0, 0.0])
    goal = np.array([0.9, 0.5, 0.0, 0.0])
    res = _grow(system, start, goal, n_vertices=1500, batch_size=batch, seed=3)
    assert res.success
    a, b = trees(res).trees
    assert a.size == 1500 and b.size == 1500  # exactly n_vertices, never more
    assert trees(res).n_ab <= 1500
    # every vertex is valid and its parent chain reaches the root
    assert np.all(system.is_valid(a.states)) and np.all(system.is_valid(b.states))
    assert a.path_to_root(a.size - 1)[-1] == 0
    # the reported closest pair is the exact minimum over all cross pairs
    d = system.distance(a.states[:, None, :], b.states[None, :, :])
    assert trees(res).d_ab == pytest.approx(d.min(), abs=1e-12)
    assert trees(res).d_ab < 0.02  # the trees met
    ia, ib = trees(res).pair
    assert system.distance(a.states[ia], b.states[ib]) == pytest.approx(trees(res).d_ab)



def _grow(system: DoubleIntegrator, start: np.ndarray, goal: np.ndarray, **options: int
          ) -> Solution:
    return BiRRTPlanner(BiRRTOptions(**options)).solve(StateProblem(start, system, goal_state=goal))

def test_same_seed_same_trees_different_seed_different_trees():
    system = DoubleIntegrator()
    start = np.array([0.1, 0.5, 0.0, 0.0])
    goal = np.array([0.9, 0.5, 0.0, 0.0])
    r1 = _grow(system, start, goal, n_vertices=300, seed=5)
    r2 = _grow(system, start, goal, n_vertices=300, seed=5)
    r3 = _grow(system, start, goal, n_vertices=300, seed=6)
    assert np.array_equal(trees(r1).trees[0].states, trees(r2).trees[0].states)
    assert not np.array_equal(trees(r1).trees[0].states[:300], trees(r3).trees[0].states[:300])


def test_tree_edges_reproduce_with_their_time_direction():
    system = DoubleIntegrator()
    start = np.array([0.1, 0.5, 0.0, 0.0])
    goal = np.array([0.9, 0.5, 0.0, 0.0])
    res = _grow(system, start, goal, n_vertices=50, seed=1)
    for tree, direction in zip(trees(res).trees, (1.0, -1.0), strict=True):
        assert tree.direction == direction
        for child in range(1, 20):
            parent = tree.parents[child]
            c = tree.controls[child][None, None, :]
            same, _ = system.propagate(tree.states[parent][None], np.array([direction]), c)
            other, _ = system.propagate(tree.states[parent][None], np.array([-direction]), c)
            assert np.array_equal(same[0, 0], tree.states[child])
            assert not np.allclose(other[0, 0], tree.states[child])
