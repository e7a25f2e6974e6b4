"""Fig. 10: the satellite-manipulator system at instants along the motion."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ffplan._types import FloatArray, IntArray
from ffplan.viz.plotting import (
    OBSTACLE_COLOR,
    PATH_COLOR,
    draw_obstacles,
    new_figure,
    workspace_labels,
)
from ffplan.viz.run_data import RunData

N_SNAPSHOTS = 8


def system_outline(run: RunData, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Satellite box edges (E, 2, 3) and the arm polyline (K, 3) in CS_ine.

    The polyline runs from the satellite frame origin through the arm joints to the end effector.

    The satellite is the first box of the collision model fixed to the base (joint 1).
    """
    model = run.chaser.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    arm = [np.array(data.oMi[j].translation) for j in range(1, model.njoints)]
    arm.append(np.array(data.oMf[run.chaser.ee_frame_id].translation))
    for geom in run.chaser.collision_model.geometryObjects:
        if geom.parentJoint == 1 and isinstance(geom.geometry, coal.Box):
            M = data.oMi[1] * geom.placement
            return box_edges(np.asarray(geom.geometry.halfSide), np.asarray(M.rotation),
                             np.asarray(M.translation)), np.array(arm)
    return np.zeros((0, 2, 3)), np.array(arm)


def box_edges(half: FloatArray, R: FloatArray, p: FloatArray) -> FloatArray:
    """The 12 edges (12, 2, 3) of a box with half sides ``half`` at pose (R, p)."""
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, -1).T
    corners = (signs * half) @ R.T + p
    pairs = [(a, b) for a in range(8) for b in range(a + 1, 8)
             if np.count_nonzero(signs[a] != signs[b]) == 1]
    return np.array([[corners[a], corners[b]] for a, b in pairs])


def snapshot_indices(run: RunData, count: int = N_SNAPSHOTS) -> IntArray:
    """Sample indices at evenly spaced times, first and last included."""
    times = np.linspace(run.t[0], run.t[-1], count)
    return np.unique(np.clip(np.searchsorted(run.t, times), 0, run.t.size - 1))


def snapshots_figure(run: RunData, count: int = N_SNAPSHOTS) -> Figure:
    """Fig. 10: snapshots (darker = later), the end-effector trace and the fixed system CoM.

    Obstacles on a moving target are drawn where they are at the end of the motion (t_c).
    """
    q_all = run.configurations()
    obstacles = run.obstacles_at(float(run.t[-1]))
    idx = snapshot_indices(run, count)
    fig = new_figure(7.5, 6.5)
    flat = run.kind.io.in_plane
    ax: Axes = fig.add_subplot(projection=None if flat else "3d")
    axes = tuple(range(run.dim))
    if flat:
        draw_obstacles(ax, obstacles)
    else:
        for ob in obstacles:
            if ob.shape == "box" and ob.size is not None:
                for e in box_edges(0.5 * np.asarray(ob.size), ob.rotation, ob.center):
                    ax.plot(*e.T, color=OBSTACLE_COLOR, linewidth=1.0)
    cmap = _shades(idx.size)
    for k, i in enumerate(idx):
        edges, arm = system_outline(run, q_all[i])
        color = cmap[k]
        label = f"t = {run.t[i]:.1f} s" if k in (0, idx.size - 1) else None
        for e in edges:
            ax.plot(*[e[:, a] for a in axes], color=color, linewidth=1.0)
        ax.plot(*[arm[:, a] for a in axes], color=color, linewidth=2.0, marker="o",
                markersize=3, label=label)
    ax.plot(*[run.ee_position[:, a] for a in axes], color=PATH_COLOR, linewidth=1.0,
            label="end-effector trace")
    ax.plot(*[[run.r_cm[a]] for a in axes], marker="+", color="black", markersize=12,
            linestyle="none", label="system CoM (fixed)")
    ax.plot(*[[run.goal_ee[a]] for a in axes], marker="x", color="black", markersize=9,
            linestyle="none", label="target")
    if flat:
        workspace_labels(ax)
    else:
        ax.set_xlabel("X (m)")
        ax.set_ylabel("Y (m)")
        ax.set_zlabel("Z (m)")  # type: ignore[attr-defined]
        ax.set_aspect("equal")
    ax.legend(fontsize="small", loc="best")
    ax.set_title("Fig. 10: the satellite-manipulator system during the motion")
    return fig


def _shades(n: int) -> list[tuple[float, float, float]]:
    """Grey-blue shades from light (start) to dark (end)."""
    return [(0.75 - 0.65 * s, 0.8 - 0.6 * s, 0.9 - 0.45 * s) for s in np.linspace(0.0, 1.0, n)]
