"""The chaser's joint paths from its trees (Alg. 1 l. 20–23).

:mod:`ffplan.planning.retrace` with the joint positions θ as the path's coordinates.
"""

from __future__ import annotations

from ffplan.dynamics.system import FreeFloatingSystem
from ffplan.planning.retrace import (
    JointPath,
    branch_path,
    connect_trees,
    connected_path,
    dense_edges,
)
from ffplan.planning.tree import Tree

__all__ = ["JointPath", "connect_trees", "dense_edges", "joint_path_from_trees",
           "joint_path_one_tree"]


def joint_path_from_trees(
    system: FreeFloatingSystem, tree_a: Tree, tree_b: Tree, ia: int, ib: int
) -> JointPath:
    """Joint path T_AB: T_A then T_B shifted so that its first point coincides with x_A.

    The shift is applied to every point of T_B (Alg. 1 l. 23), so the path ends at
    θ(t_f) + (θ_A − θ_B): the final error the paper studies in section 7.
    """
    return connected_path(system, tree_a, tree_b, ia, ib, system.theta)


def joint_path_one_tree(system: FreeFloatingSystem, tree: Tree, index: int) -> JointPath:
    """Joint path from the root of a forward tree to ``index`` (one-directional RRT)."""
    return branch_path(system, tree, index, system.theta)
