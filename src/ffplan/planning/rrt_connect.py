"""Kinematic RRT-Connect between two points, with a state carried along every motion.

A bi-directional RRT of straight motions (Kuffner & LaValle 2000): one tree grows towards a
random sample, the other greedily towards the new vertex. The motions are checked by a
:class:`MotionValidator`, which carries a state along them that the motion so far determines
(for a free-floating arm, the base attitude its joint path turns): every vertex of a
:class:`CarryTree` keeps the state its tree path leads to (tree A from the start's, tree B from
the goal's, the state a path followed backwards from the goal leaves). The nearest vertex is
exact (:class:`~ffplan.planning.nearest.NearestNeighbors`), not a linear scan.
Where the trees meet, the states the two trees carry there need not agree: a connection is kept
only if the whole path, followed from the start with the states it carries itself, is valid
(otherwise the trees grow on; the first connection is the fallback). The path is then shortened
by random shortcuts, re-checked the same way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ffplan._types import FloatArray
from ffplan.planning.nearest import NearestNeighbors


class MotionValidator(Protocol):
    """Validity of straight motions between points, along which a state is carried.

    Points are vectors in the box [lo, hi] (joint positions, say). A motion between two points
    is the straight segment; along it the validator carries a state that the motion so far
    determines (opaque to the planner, a float vector): whether a segment is valid may depend
    on it, and the segment's end gets the state the segment leads to.
    """

    lo: FloatArray
    hi: FloatArray
    #: largest coordinate change between two checked points of a motion
    edge_step: float

    def edge(self, a: FloatArray, b: FloatArray, carry_a: FloatArray
             ) -> tuple[bool, FloatArray]:
        """(valid, state carried to b) of the straight motion a → b from the state carry_a."""
        ...

    def path(self, points: FloatArray, carry0: FloatArray) -> tuple[bool, FloatArray]:
        """(valid, state carried to the end) of the motion through points (m, dim) from carry0.

        The rows are close enough to be checked as they are (see :func:`densify`).
        """
        ...


def _euclidean(a: FloatArray, b: FloatArray) -> FloatArray:
    """Euclidean distance between points (broadcasting), as ``np.linalg.norm`` rounds it."""
    return np.linalg.norm(a - b, axis=-1)


def _identity(points: FloatArray) -> FloatArray:
    return points


class CarryTree:
    """Points joined by straight motions; every vertex carries the state its tree path leads to.

    The nearest vertex is exact in the Euclidean metric (:class:`NearestNeighbors`, compiled:
    one Euclidean group, the point itself), ties to the lowest index, as ``np.argmin`` of the
    distances would give. The distances are those of ``np.linalg.norm`` to the last bit (the
    squares summed in order; checked up to 7 coordinates in ``tests/planning/test_rrt_connect.py``).

    Args:
        root: root point (dim,).
        carry: the state carried at the root (opaque to the tree).
    """

    def __init__(self, root: FloatArray, carry: FloatArray) -> None:
        root = np.asarray(root, dtype=float)
        self.nn = NearestNeighbors(root.size, _euclidean, _identity, (root.size,), ("euclidean",))
        self.nn.add(root[None, :])
        self.carried = [np.asarray(carry, dtype=float)]
        self.parent = [-1]

    def __len__(self) -> int:
        return self.nn.size

    @property
    def points(self) -> FloatArray:
        """Vertex points (size, dim)."""
        return self.nn.states[: self.nn.size]

    def nearest(self, point: FloatArray) -> int:
        """Index of the vertex nearest to ``point``."""
        return int(self.nn.nearest(point[None, :])[0][0])

    def add(self, point: FloatArray, carry: FloatArray, parent: int) -> int:
        """Add a vertex reached from ``parent`` with the carried state; its index."""
        self.nn.add(point[None, :])
        self.carried.append(carry)
        self.parent.append(parent)
        return self.nn.size - 1

    def path(self, i: int) -> list[FloatArray]:
        """Points from vertex i back to the root."""
        out = []
        while i >= 0:
            out.append(self.points[i])
            i = self.parent[i]
        return out


@dataclass(frozen=True)
class RRTConnectOptions:
    """Settings of :func:`rrt_connect`.

    Attributes:
        step_rad: largest extension (Euclidean norm of the point change, rad for joints).
        edge_step_rad: largest coordinate change between checked points (rad); the validator
            is built with it (:attr:`MotionValidator.edge_step`).
        max_vertices: give up after this many vertices in both trees.
        shortcut_rounds: random shortcut attempts on the found path.
        max_rejections: connections whose path is invalid with its own carried states before
            the first of them is returned anyway (a later stage then has to repair it).
        sample_span_rad: samples lie within this of the start/goal range (and within the
            validator's box).
    """

    step_rad: float = 0.6
    edge_step_rad: float = 0.02
    max_vertices: int = 4000
    shortcut_rounds: int = 60
    max_rejections: int = 4
    sample_span_rad: float = np.pi


def rrt_connect(validator: MotionValidator, start: FloatArray, start_carry: FloatArray,
                goal: FloatArray, goal_carry: FloatArray, rng: np.random.Generator,
                options: RRTConnectOptions | None = None) -> FloatArray | None:
    """A valid path of waypoints (m, dim) start → goal, or None.

    Args:
        validator: checks the motions and carries their state.
        start: start point.
        start_carry: the state carried at the start.
        goal: goal point.
        goal_carry: the state carried at the goal (tree B's vertices carry the state a path
            from them to the goal must leave with).
        rng: random generator (same seed, same path).
        options: settings (``edge_step_rad`` is the validator's).
    """
    o = options or RRTConnectOptions()
    lo = np.maximum(validator.lo, np.minimum(start, goal) - o.sample_span_rad)
    hi = np.minimum(validator.hi, np.maximum(start, goal) + o.sample_span_rad)
    ta, tb = CarryTree(start, start_carry), CarryTree(goal, goal_carry)
    carry0 = np.atleast_1d(start_carry)
    free, _ = validator.edge(start, goal, carry0)
    if free:
        return np.vstack([start, goal])
    trees = [ta, tb]
    fallback = None
    rejections = 0
    while len(ta) + len(tb) < o.max_vertices:
        target = rng.uniform(lo, hi)
        grow, other = trees
        new = extend(grow, target, o.step_rad, validator)
        if new is not None:
            reached = connect(other, grow.points[new], o.step_rad, validator)
            if reached is not None:
                pa = grow.path(new)[::-1]
                pb = other.path(reached)
                path = np.vstack(pa + pb) if grow is ta else np.vstack(pb[::-1] + pa[::-1])
                # tree B's states are carried from the goal; followed from the start the
                # motion carries others: keep the path only if it is valid with its own
                free, _ = validator.path(densify(path, validator.edge_step), carry0)
                if free:
                    return shortcut(path, carry0, validator, rng, o.shortcut_rounds)
                if fallback is None:
                    fallback = path
                rejections += 1
                if rejections >= o.max_rejections:
                    break
        trees.reverse()
    if fallback is None:
        return None
    return shortcut(fallback, carry0, validator, rng, o.shortcut_rounds)


def extend(tree: CarryTree, target: FloatArray, step: float, validator: MotionValidator
           ) -> int | None:
    """One step of at most ``step`` from the nearest vertex towards target: the new index."""
    i = tree.nearest(target)
    a = tree.points[i]
    d = target - a
    dist = float(np.linalg.norm(d))
    b = target if dist <= step else a + d * (step / dist)
    free, carry_b = validator.edge(a, b, tree.carried[i])
    if not free:
        return None
    return tree.add(b, carry_b, i)


def connect(tree: CarryTree, target: FloatArray, step: float, validator: MotionValidator
            ) -> int | None:
    """Extend greedily towards target; the vertex index that reaches it, or None."""
    while True:
        new = extend(tree, target, step, validator)
        if new is None:
            return None
        if np.allclose(tree.points[new], target):
            return new


def shortcut(path: FloatArray, carry0: FloatArray, validator: MotionValidator,
             rng: np.random.Generator, rounds: int) -> FloatArray:
    """Random shortcuts between waypoints, each kept if the whole path stays valid."""
    for _ in range(rounds):
        if path.shape[0] <= 2:
            break
        i, j = sorted(rng.choice(path.shape[0], size=2, replace=False))
        if j - i < 2:
            continue
        trial = np.vstack([path[: i + 1], path[j:]])
        free, _ = validator.path(densify(trial, validator.edge_step), carry0)
        if free:
            path = trial
    return path


def densify(path: FloatArray, step: float) -> FloatArray:
    """The waypoint path with coordinate steps of at most ``step`` between rows."""
    path = np.asarray(path, dtype=float)
    if path.shape[0] < 2:
        return path.copy()
    d = np.diff(path, axis=0)
    per = np.maximum(1, np.ceil(np.max(np.abs(d), axis=1) / step)).astype(int)
    seg = np.repeat(np.arange(per.size), per)  # segment of every new row
    k = np.arange(seg.size) - np.repeat(np.cumsum(per) - per, per) + 1  # 1..per within it
    s = k * (1.0 / per[seg])  # as np.linspace(0, 1, per + 1)[1:] has it, the last exactly 1
    s[k == per[seg]] = 1.0
    s = s[:, None]
    return np.vstack([path[:1], path[seg] + s * d[seg]])
