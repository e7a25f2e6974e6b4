"""Figs. 3–6: the trees in joint space and in end-effector space, the connecting path in green."""

from __future__ import annotations

from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from ffplan._types import FloatArray, IntArray
from ffplan.viz.plotting import (
    PATH_COLOR,
    TREE_COLORS,
    draw_obstacles,
    new_figure,
    workspace_labels,
)
from ffplan.viz.projection import (
    edge_segments,
    end_effector_positions,
    path_to_root,
    split_states,
)
from ffplan.viz.run_data import RunData


def tree_path(run: RunData, which: int) -> IntArray:
    """Vertices of tree ``which`` on the connecting path, ordered in time.

    Tree A: root (start) → x_A. Tree B (grown backward): x_B → root (goal).
    """
    tree = run.trees[which]
    path = path_to_root(tree.parents, run.pair[which])
    return path[::-1] if which == 0 else path


def joint_space_figure(run: RunData, which: int) -> Figure:
    """Fig. 3 (tree A) or Fig. 5 (tree B): the tree projected on (θ1, θ2), joint limits dashed."""
    name = "AB"[which]
    tree = run.trees[which]
    theta, _, _ = split_states(run.chaser, tree.states)
    fig = new_figure(6.5, 5.5)
    ax = fig.add_subplot()
    _draw_tree(ax, theta[:, :2], tree.parents, TREE_COLORS[name], f'"{name}" tree')
    path = tree_path(run, which)
    label = "T_A (start → A-B)" if which == 0 else "T_B (A-B → goal)"
    ax.plot(theta[path, 0], theta[path, 1], color=PATH_COLOR, linewidth=2.0,
            label="path (start → closest to the target)" if _one_tree(run) else label)
    _mark_ends(ax, theta[:, :2], path, which, _one_tree(run))
    lo, hi = run.chaser.lower_limits, run.chaser.upper_limits
    for k, axline in enumerate((ax.axvline, ax.axhline)):
        for value in (lo[k], hi[k]):
            axline(value, color="red", linestyle="--", linewidth=1.2,
                   label="joint limits" if (k, value) == (0, lo[0]) else None)
    ax.set_xlabel(r"$\theta_1$ (rad)")
    ax.set_ylabel(r"$\theta_2$ (rad)")
    ax.set_title(f'Fig. {3 if which == 0 else 5}: the "{name}" tree in joint space '
                 f"({tree.states.shape[0]} vertices)")
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, alpha=0.3)
    return fig


def end_effector_space_figure(run: RunData, which: int) -> Figure:
    """Fig. 4 (tree A) or Fig. 6 (tree B): the tree in end-effector space, obstacles in red.

    3D runs get two panels, the XY and XZ projections.
    """
    name = "AB"[which]
    tree = run.trees[which]
    theta, _, att = split_states(run.chaser, tree.states)
    ee = end_effector_positions(run.chaser, theta, att, run.r_cm)
    planes = [(0, 1)] if run.kind.io.in_plane else [(0, 1), (0, 2)]
    fig = new_figure(6.5 * len(planes), 5.5)
    path = tree_path(run, which)
    for k, plane in enumerate(planes):
        ax = fig.add_subplot(1, len(planes), k + 1)
        pts = ee[:, list(plane)]
        _draw_tree(ax, pts, tree.parents, TREE_COLORS[name], f'"{name}" tree')
        ax.plot(pts[path, 0], pts[path, 1], color=PATH_COLOR, linewidth=2.0,
                label="end-effector path of " + ("T_A" if which == 0 else "T_B"))
        _mark_ends(ax, pts, path, which, _one_tree(run))
        draw_obstacles(ax, run.scenario.obstacles, plane)
        workspace_labels(ax, plane)
        ax.legend(loc="best", fontsize="small")
    fig.suptitle(f'Fig. {4 if which == 0 else 6}: the "{name}" tree in end-effector space')
    return fig


def _draw_tree(ax: Axes, points: FloatArray, parents: IntArray, color: str, label: str) -> None:
    segments = edge_segments(points, parents)
    width = 0.5 if segments.shape[0] < 5000 else 0.25
    ax.add_collection(LineCollection(list(segments), colors=color, linewidths=width, alpha=0.6,
                                     label=label))
    ax.autoscale_view()


def _one_tree(run: RunData) -> bool:
    return len(run.trees) == 1 or len(run.pair) < 2 or run.pair[1] < 0


def _mark_ends(ax: Axes, points: FloatArray, path: IntArray, which: int, one_tree: bool
               ) -> None:
    """The root (start or goal) and the connecting vertex, labelled "A-B" as in the paper.

    A one-tree planner has no connection: its path ends at the vertex closest to the target.
    """
    root, joint = (path[0], path[-1]) if which == 0 else (path[-1], path[0])
    ax.plot(*points[root], marker="o", color="black", markersize=6, linestyle="none",
            label="start" if which == 0 else "goal")
    text = "best" if one_tree else "A-B"
    ax.plot(*points[joint], marker="*", color=PATH_COLOR, markeredgecolor="black",
            markersize=12, linestyle="none",
            label="closest to the target" if one_tree else "connection A-B")
    ax.annotate(text, points[joint], textcoords="offset points", xytext=(6, 6),
                fontweight="bold")
