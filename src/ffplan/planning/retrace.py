"""Retrace the tree paths (Alg. 1 l. 20–22) and connect them by shifting T_B (l. 23).

A tree stores for every vertex only its parent and the control of the edge. Retracing
re-propagates those controls through the system's :class:`~ffplan.planning.roles.
RecordingPropagator`, which gives the states of every integration step of an edge; the
vertices come out bit for bit. The connection shifts T_B in the path's coordinates (the
chaser's joint positions θ: ``coordinates=system.theta``) so that its first point meets x_A.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.planning.roles import RecordingPropagator
from ffplan.planning.tree import Tree

#: the coordinates a path is given in, of states (M, dim) → (M, n) (the chaser: θ)
Coordinates = Callable[[FloatArray], FloatArray]


@dataclass(frozen=True)
class JointPath:
    """Path coordinates (the chaser's joint positions) sampled uniformly in time.

    Attributes:
        t: sample times (s), uniform.
        theta: coordinates (N, n) (the chaser: rad).
        t_connect: time of the connection point t_AB (s), if any.
        shift: shift applied to T_B (the chaser: rad), if any.
    """

    t: FloatArray
    theta: FloatArray
    t_connect: float | None = None
    shift: FloatArray | None = None


def dense_edges(system: RecordingPropagator, tree: Tree, path: IntArray) -> FloatArray:
    """States along a root-first vertex path, every recorded step, in the tree's time direction.

    All edges of the path are re-propagated in one batched call from their parent states with
    the stored controls; this reproduces the vertices bit for bit.

    Args:
        system: the propagator that grew the tree.
        tree: the tree.
        path: vertex indices from the root to the end vertex.

    Returns:
        (len(path) − 1)·steps + 1 states in the order of integration.
    """
    if len(path) < 2:
        return tree.states[path].copy()
    parents, children = path[:-1], path[1:]
    direction = np.full(len(children), float(tree.direction))
    steps = system.record(tree.states[parents], direction, tree.controls[children])
    return np.concatenate([tree.states[path[:1]], steps.reshape(-1, steps.shape[-1])])


def connect_trees(system: RecordingPropagator, tree_a: Tree, tree_b: Tree, ia: int, ib: int
                  ) -> tuple[FloatArray, FloatArray, int]:
    """T_A (x(0) → x_A) and T_B (x_B → x(t_f)) as dense forward-time states.

    Returns:
        states of T_A, states of T_B (not shifted), and the index of x_A in the joined list.
    """
    path_a = tree_a.path_to_root(ia)[::-1]
    t_a = dense_edges(system, tree_a, path_a)
    path_b = tree_b.path_to_root(ib)[::-1]  # root x(t_f) first, integrated backward in time
    t_b = dense_edges(system, tree_b, path_b)[::-1]  # forward time: x_B → x(t_f)
    return t_a, t_b, len(t_a) - 1


def connected_path(system: RecordingPropagator, tree_a: Tree, tree_b: Tree, ia: int, ib: int,
                   coordinates: Coordinates) -> JointPath:
    """Path T_AB: T_A then T_B shifted so that its first point coincides with x_A.

    The shift is applied to every point of T_B (Alg. 1 l. 23), so the path ends at
    θ(t_f) + (θ_A − θ_B): the final error the paper studies in section 7.

    Args:
        system: the propagator that grew the trees.
        tree_a: the forward tree.
        tree_b: the backward tree.
        ia: the connected vertex of tree A (the closest pair's).
        ib: the connected vertex of tree B.
        coordinates: the path's coordinates of states (the chaser: ``system.theta``).
    """
    t_a, t_b, _ = connect_trees(system, tree_a, tree_b, ia, ib)
    th_a, th_b = coordinates(t_a), coordinates(t_b)
    shift = th_a[-1] - th_b[0]
    theta = np.concatenate([th_a, th_b[1:] + shift])
    t = np.arange(theta.shape[0], dtype=np.float64) * system.record_step_s
    return JointPath(t, theta, t_connect=float(t[len(th_a) - 1]), shift=shift)


def branch_path(system: RecordingPropagator, tree: Tree, index: int, coordinates: Coordinates
                ) -> JointPath:
    """Path from the root of a forward tree to ``index`` (one-directional RRT)."""
    theta = coordinates(dense_edges(system, tree, tree.path_to_root(index)[::-1]))
    t = np.arange(theta.shape[0], dtype=np.float64) * system.record_step_s
    return JointPath(t, theta)
