"""Retrace the tree paths (Alg. 1 l. 20–22) and connect them by shifting T_B's joints (l. 23)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.dynamics.propagation import BatchState
from ffplan.dynamics.system import FreeFloatingSystem
from ffplan.planning.tree import Tree


@dataclass(frozen=True)
class JointPath:
    """Joint positions sampled uniformly in time.

    Attributes:
        t: sample times (s), uniform.
        theta: joint positions (N, n), rad.
        t_connect: time of the connection point t_AB (s), if any.
        shift: joint shift applied to T_B (rad), if any.
    """

    t: FloatArray
    theta: FloatArray
    t_connect: float | None = None
    shift: FloatArray | None = None


def dense_edges(system: FreeFloatingSystem, tree: Tree, path: IntArray) -> FloatArray:
    """States along a root-first vertex path, every RK4 step, in the tree's time direction.

    All edges of the path are re-propagated in one batched call from their parent states with
    the stored controls; this reproduces the vertices bit for bit.

    Args:
        system: the system that grew the tree.
        tree: the tree.
        path: vertex indices from the root to the end vertex.

    Returns:
        (len(path)−1)·k_RK + 1 states in the order of integration.
    """
    if len(path) < 2:
        return tree.states[path].copy()
    parents, children = path[:-1], path[1:]
    start = tree.states[parents]
    st = BatchState(system.theta(start).copy(), system.velocity(start).copy(),
                    system.attitude(start).copy())
    o = system.options
    dt = np.full(len(children), tree.direction * o.t_rk_s)
    _, hist = system.propagator.propagate(st, tree.controls[children], dt, o.k_rk, o.u_rrt_nm,
                                          o.g_rrt, record=True)
    steps = np.stack([system.pack(h.theta, h.v, h.att) for h in hist[1:]], axis=1)
    return np.concatenate([tree.states[path[:1]], steps.reshape(-1, system.dim)])


def connect_trees(
    system: FreeFloatingSystem, tree_a: Tree, tree_b: Tree, ia: int, ib: int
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


def joint_path_from_trees(
    system: FreeFloatingSystem, tree_a: Tree, tree_b: Tree, ia: int, ib: int
) -> JointPath:
    """Joint path T_AB: T_A then T_B shifted so that its first point coincides with x_A.

    The shift is applied to every point of T_B (Alg. 1 l. 23), so the path ends at
    θ(t_f) + (θ_A − θ_B): the final error the paper studies in section 7.
    """
    t_a, t_b, _ = connect_trees(system, tree_a, tree_b, ia, ib)
    th_a, th_b = system.theta(t_a), system.theta(t_b)
    shift = th_a[-1] - th_b[0]
    theta = np.concatenate([th_a, th_b[1:] + shift])
    dt = system.options.t_rk_s
    t = np.arange(theta.shape[0], dtype=np.float64) * dt
    return JointPath(t, theta, t_connect=float(t[len(th_a) - 1]), shift=shift)


def joint_path_one_tree(system: FreeFloatingSystem, tree: Tree, index: int) -> JointPath:
    """Joint path from the root of a forward tree to ``index`` (one-directional RRT)."""
    states = dense_edges(system, tree, tree.path_to_root(index)[::-1])
    theta = system.theta(states)
    t = np.arange(theta.shape[0], dtype=np.float64) * system.options.t_rk_s
    return JointPath(t, theta)
