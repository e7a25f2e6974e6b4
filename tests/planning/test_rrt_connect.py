"""Kinematic RRT-Connect on a toy: a point in the unit square round a disc, carrying its winding.

The carried state is the angle the motion so far has swept round the disc's centre: like a
free-floating base's attitude along a joint path, it depends on the way taken, and a motion
followed backwards undoes it. A tether-like rule (the winding may not fall below, or rise
above, a limit) makes validity depend on it, so that only one way round the disc is valid.
"""

from __future__ import annotations

import numpy as np
import pytest

from ffplan.planning.rrt_connect import (
    CarryTree,
    RRTConnectOptions,
    densify,
    extend,
    rrt_connect,
)

CENTRE = np.array([0.5, 0.5])
RADIUS = 0.2
START = np.array([0.1, 0.5])  # left of the disc: at angle π round the centre
GOAL = np.array([0.9, 0.5])  # right of it: at angle 0
OPTIONS = RRTConnectOptions(step_rad=0.1, edge_step_rad=0.01, max_vertices=3000,
                            max_rejections=50)


class Winding:
    """Motions of a point in [0, 1]² outside a disc; the carried state is the winding angle.

    The validator keeps ``margin`` (one edge step) off the disc, so that the straight pieces
    between checked points clear the disc itself.
    """

    def __init__(self, edge_step: float = OPTIONS.edge_step_rad, limit: float | None = None,
                 sign: float = 1.0) -> None:
        self.lo, self.hi = np.zeros(2), np.ones(2)
        self.edge_step = edge_step
        self.margin = edge_step
        self.limit, self.sign = limit, sign  # valid while sign·winding ≥ −limit
        self.calls = 0

    def swept(self, points: np.ndarray) -> np.ndarray:
        """Angle swept round the centre on each step between rows (each below π)."""
        r = points - CENTRE
        cross = r[:-1, 0] * r[1:, 1] - r[:-1, 1] * r[1:, 0]
        dot = np.sum(r[:-1] * r[1:], axis=1)
        return np.arctan2(cross, dot)

    def path(self, points, carry0):
        self.calls += 1
        carry0 = np.atleast_1d(carry0)
        winding = carry0[0] + np.concatenate([[0.0], np.cumsum(self.swept(points))])
        free = bool(np.all(points >= self.lo) and np.all(points <= self.hi)
                    and np.all(np.linalg.norm(points - CENTRE, axis=1) > RADIUS + self.margin))
        if self.limit is not None:
            free = free and bool(np.all(self.sign * winding >= -self.limit))
        return free, np.array([winding[-1]])

    def edge(self, a, b, carry_a):
        m = max(2, int(np.ceil(np.max(np.abs(b - a)) / self.edge_step)) + 1)
        return self.path(a + np.linspace(0.0, 1.0, m)[:, None] * (b - a), carry_a)


def test_a_free_straight_motion_is_the_path():
    path = rrt_connect(Winding(), np.array([0.1, 0.1]), np.zeros(1), np.array([0.9, 0.1]),
                       np.zeros(1), np.random.default_rng(0), OPTIONS)
    np.testing.assert_array_equal(path, [[0.1, 0.1], [0.9, 0.1]])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_path_joins_start_to_goal_round_the_disc(seed: int):
    path = rrt_connect(Winding(), START, np.zeros(1), GOAL, np.zeros(1),
                       np.random.default_rng(seed), OPTIONS)
    assert path is not None
    np.testing.assert_array_equal(path[0], START)
    np.testing.assert_array_equal(path[-1], GOAL)
    fine = densify(path, OPTIONS.edge_step_rad / 20)  # far finer than the validator's check
    assert np.min(np.linalg.norm(fine - CENTRE, axis=1)) > RADIUS
    assert np.all(np.linalg.norm(np.diff(path, axis=0), axis=1) > 0)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_carried_state_decides_the_way_round(sign: float):
    """Only one way round keeps the winding within its limit: the path takes it."""
    check = Winding(limit=0.1, sign=sign)
    for seed in range(3):
        path = rrt_connect(check, START, np.zeros(1), GOAL, np.zeros(1),
                           np.random.default_rng(seed), OPTIONS)
        assert path is not None
        free, end = check.path(densify(path, check.edge_step), np.zeros(1))
        assert free
        # from angle π to angle 0: +π counter-clockwise (below the disc), −π clockwise
        assert end[0] == pytest.approx(sign * np.pi, abs=1e-9)


def test_vertices_carry_the_state_of_their_tree_path():
    check = Winding(limit=0.1)
    tree = CarryTree(START, np.array([0.25]))
    rng = np.random.default_rng(3)
    for _ in range(400):
        extend(tree, rng.uniform(check.lo, check.hi), 0.1, check)
    assert len(tree) > 100
    for i in range(len(tree)):
        way = np.vstack(tree.path(i)[::-1])
        free, end = check.path(densify(way, check.edge_step), np.array([0.25]))
        assert free  # an edge that broke the limit was not added
        assert tree.carried[i][0] == pytest.approx(end[0], abs=1e-12)
    assert min(c[0] for c in tree.carried) >= -0.1


@pytest.mark.parametrize("dim", [2, 3, 6, 7])
def test_the_nearest_vertex_is_the_brute_force_argmin_to_the_last_bit(dim: int):
    """Exact nearest, ties to the lowest index, the distances those of np.linalg.norm."""
    rng = np.random.default_rng(dim)
    tree = CarryTree(rng.uniform(-3, 3, dim), np.zeros(1))
    for k in range(700):  # past the buffer: most vertices sit in KD-trees
        point = tree.points[k // 2].copy() if k % 50 == 7 else rng.uniform(-3, 3, dim)
        tree.add(point, np.zeros(1), 0)
    queries = np.vstack([rng.uniform(-3, 3, (300, dim)), tree.points[8:701:50]])
    for q in queries:
        d = np.linalg.norm(tree.points - q, axis=1)
        i, dist = tree.nn.nearest(q[None, :])
        assert int(i[0]) == int(np.argmin(d)) == tree.nearest(q)
        assert float(dist[0]) == float(d.min())


def test_same_seed_same_path():
    a = rrt_connect(Winding(), START, np.zeros(1), GOAL, np.zeros(1),
                    np.random.default_rng(5), OPTIONS)
    b = rrt_connect(Winding(), START, np.zeros(1), GOAL, np.zeros(1),
                    np.random.default_rng(5), OPTIONS)
    np.testing.assert_array_equal(a, b)


def test_densify_keeps_the_waypoints_and_bounds_the_steps():
    path = np.array([[0.0, 0.0], [0.35, 0.1], [0.35, 0.1], [-0.2, 0.6]])
    out = densify(path, 0.05)
    assert np.max(np.abs(np.diff(out, axis=0))) <= 0.05 + 1e-15
    # every waypoint is a row (a + 1·(b − a), within rounding of b)
    for w in path:
        assert np.min(np.max(np.abs(out - w), axis=1)) <= 1e-15
    np.testing.assert_array_equal(out[0], path[0])
