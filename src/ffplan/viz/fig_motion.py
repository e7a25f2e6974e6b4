"""Figs. 7–9 and 11–13: joints, end effector, attitude, joint rates and torques over time.

Figs. 7–9 overlay other runs of the same scenario (the paper compares the bi-directional RRT
with the one-tree RRT and APF); the other figures show the run itself.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ffplan._types import BoolArray, FloatArray
from ffplan.viz.plotting import (
    AXIS_NAMES,
    RUN_COLORS,
    RUN_STYLES,
    draw_obstacles,
    mark_time,
    new_figure,
    workspace_labels,
)
from ffplan.viz.run_data import RunData

#: width of the zoom windows of Fig. 13 (s), as in the paper
ZOOM_WINDOW_S = 1.0


def _grid(n: int) -> tuple[int, int]:
    return (1, n) if n <= 3 else (2, (n + 1) // 2)


@dataclass(frozen=True)
class Style:
    """How one run is drawn on the overlay figures."""

    color: str
    linestyle: str | tuple[int, tuple[int, ...]]
    label: str


def _styled(runs: Sequence[RunData],
            labels: Sequence[str] | None = None) -> list[tuple[RunData, Style]]:
    labels = [r.label for r in runs] if labels is None else list(labels)
    out = []
    for k, r in enumerate(runs):
        label = labels[k] if labels.count(labels[k]) == 1 else f"{labels[k]} ({r.outdir.name})"
        out.append((r, Style(RUN_COLORS[k % len(RUN_COLORS)], RUN_STYLES[k % len(RUN_STYLES)],
                             label)))
    return out


def joints_figure(runs: Sequence[RunData], labels: Sequence[str] | None = None,
                  title: str = "Fig. 7: positions of the manipulator joints",
                  same_system: bool = True) -> Figure:
    """Fig. 7 (and Fig. 16): joint positions over time, one panel per joint.

    Args:
        runs: the runs; the first one's goal joints and t_AB are marked.
        labels: legend label per run (default: the planner names).
        title: the figure title.
        same_system: the runs share one system; when False (other satellite masses), the
            goal joints and the connection time, which differ between the runs, are not drawn.
    """
    run = runs[0]
    rows, cols = _grid(run.n_joints)
    fig = new_figure(4.5 * cols, 3.6 * rows)
    for j in range(run.n_joints):
        ax = fig.add_subplot(rows, cols, j + 1)
        for r, st in _styled(runs, labels):
            ax.plot(r.t, r.theta[:, j], color=st.color, linestyle=st.linestyle, label=st.label)
        if same_system:
            ax.axhline(run.goal_joints[j], color="0.3", linestyle=":", linewidth=1.0,
                       label="goal")
            mark_time(ax, run.t_connect)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(rf"$\theta_{{{j + 1}}}$ (rad)")
        ax.set_title(f"joint {j + 1} ({run.chaser.joint_names[j]})", fontsize="medium")
        ax.grid(True, alpha=0.3)
        if j == 0:
            ax.legend(fontsize="small")
    fig.suptitle(title)
    return fig


def end_effector_figure(runs: Sequence[RunData], labels: Sequence[str] | None = None,
                        title: str = "Fig. 8: end-effector position",
                        same_system: bool = True) -> Figure:
    """Fig. 8 (and Fig. 17): the end-effector position components over time (CS_ine).

    Arguments as for ``joints_figure``; the target is marked in either case.
    """
    run = runs[0]
    fig = new_figure(4.5 * run.dim, 3.8)
    for a in range(run.dim):
        ax = fig.add_subplot(1, run.dim, a + 1)
        for r, st in _styled(runs, labels):
            ax.plot(r.t, r.ee_position[:, a], color=st.color, linestyle=st.linestyle,
                    label=st.label)
        ax.axhline(run.goal_ee[a], color="0.3", linestyle=":", linewidth=1.0, label="target")
        if same_system:
            mark_time(ax, run.t_connect)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"end effector {AXIS_NAMES[a]} (m)")
        ax.grid(True, alpha=0.3)
        if a == 0:
            ax.legend(fontsize="small")
    fig.suptitle(title)
    return fig


#: names of the interface attitude's components, by their number (``kind.io.n_interface``)
ATTITUDE_NAMES = {1: [r"$\psi_s$"], 3: ["yaw", "pitch", "roll"]}


def attitude_degrees(run: RunData) -> tuple[FloatArray, FloatArray, list[str]]:
    """Satellite attitude over time and at the goal, degrees, as at the interface.

    Planar: ψ (unwrapped along the run); 3D: ZYX Euler angles, unwrapped over time.
    """
    kind = run.kind
    series = np.unwrap(kind.io.interface_values(run.att), axis=0)
    goal = kind.io.interface_values(kind.element(run.goal_att))
    return np.rad2deg(series), np.rad2deg(goal), ATTITUDE_NAMES[kind.io.n_interface]


def path_attitude_figure(runs: Sequence[RunData], labels: Sequence[str] | None = None,
                         title: str = "Fig. 9: end-effector path and satellite attitude",
                         same_system: bool = True) -> Figure:
    """Fig. 9 (and Fig. 18): the end-effector path on the XY plane and the satellite attitude.

    Arguments as for ``joints_figure``; start, target and goal attitude are marked in either case.
    Obstacles on a moving target are drawn where they are at the end of the motion (t_c).
    """
    run = runs[0]
    fig = new_figure(11.0, 4.8)
    ax = fig.add_subplot(1, 2, 1)
    draw_obstacles(ax, run.obstacles_at(float(run.t[-1])))
    for r, st in _styled(runs, labels):
        ax.plot(r.ee_position[:, 0], r.ee_position[:, 1], color=st.color, linestyle=st.linestyle,
                label=st.label)
    ax.plot(*run.ee_position[0, :2], "ko", label="start")
    ax.plot(*run.goal_ee[:2], marker="x", color="black", markersize=9, linestyle="none",
            label="target")
    workspace_labels(ax)
    ax.set_title("end-effector path (XY)", fontsize="medium")
    ax.legend(fontsize="small")
    ax = fig.add_subplot(1, 2, 2)
    component_styles = ("-", "--", ":")  # 3D: yaw, pitch, roll
    for r, st in _styled(runs, labels):
        deg, _, names = attitude_degrees(r)
        one = deg.shape[1] == 1  # one component: the run's own style
        for c in range(deg.shape[1]):
            linestyle = st.linestyle if one else component_styles[c]
            label = st.label if one else f"{st.label}: {names[c]}"
            ax.plot(r.t, deg[:, c], color=st.color, linestyle=linestyle, label=label)
    _, goal, names = attitude_degrees(run)
    one = goal.size == 1
    for c, value in enumerate(goal):
        ax.axhline(value, color="0.3", linewidth=1.0, alpha=0.8,
                   linestyle=":" if one else component_styles[c],
                   label="goal" if one else f"goal {names[c]}")
    if same_system:
        mark_time(ax, run.t_connect)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"{names[0]} (deg)" if one else "satellite attitude (deg)")
    ax.set_title("orientation of the chaser satellite", fontsize="medium")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    fig.suptitle(title)
    return fig


def _per_joint(ax: Axes, run: RunData, values: FloatArray, ylabel: str,
               mask: BoolArray | None = None) -> None:
    t = run.t if mask is None else run.t[mask]
    for j in range(run.n_joints):
        y = values[:, j] if mask is None else values[mask, j]
        ax.plot(t, y, label=f"joint {j + 1}", linestyle=RUN_STYLES[j % len(RUN_STYLES)])
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)


def velocities_figure(run: RunData) -> Figure:
    """Fig. 11: joint velocities."""
    fig = new_figure(8.0, 4.0)
    ax = fig.add_subplot()
    _per_joint(ax, run, run.dtheta, r"$\dot\theta$ (rad/s)")
    mark_time(ax, run.t_connect)
    ax.legend(fontsize="small")
    ax.set_title("Fig. 11: velocities of the manipulator joints")
    return fig


def torques_figure(run: RunData) -> Figure:
    """Fig. 12: control torques over the whole trajectory."""
    fig = new_figure(8.0, 4.0)
    ax = fig.add_subplot()
    _per_joint(ax, run, run.tau, r"$\tau$ (N$\cdot$m)")
    mark_time(ax, run.t_connect)
    ax.legend(fontsize="small")
    ax.set_title("Fig. 12: control torques in the manipulator joints "
                 f"(max |τ| = {np.max(np.abs(run.tau)):.2f} N·m)")
    return fig


def zoom_windows(run: RunData, width_s: float = ZOOM_WINDOW_S) -> list[tuple[str, float, float]]:
    """Fig. 13's time windows: near the obstacle and around the connection t_AB.

    The first window is centred where the end effector is closest to an obstacle (the paper's
    4–5 s), the second on t_AB (10.5–11.5 s in the paper); without obstacles or connection,
    the window around the largest torque. Obstacles on a moving target count where they are
    at the end of the motion.
    """
    windows = []
    obstacles = run.obstacles_at(float(run.t[-1]))
    if obstacles:
        centres = np.array([ob.center for ob in obstacles])
        d = np.linalg.norm(run.ee_position[:, None, :] - centres[None, :, :], axis=2).min(axis=1)
        windows.append(("end effector near the obstacle", float(run.t[np.argmin(d)])))
    if run.t_connect is not None:
        windows.append(("connection of T_A and T_B", run.t_connect))
    if not windows:
        windows.append(("largest torque", float(run.t[np.argmax(np.abs(run.tau).max(axis=1))])))
    t0, t1 = float(run.t[0]), float(run.t[-1])
    out = []
    for title, centre in windows:
        lo = min(max(centre - 0.5 * width_s, t0), max(t1 - width_s, t0))
        out.append((title, lo, min(lo + width_s, t1)))
    return out


def torque_zoom_figure(run: RunData) -> Figure:
    """Fig. 13: torques in 1 s windows; the connection point as a dashed grey line."""
    windows = zoom_windows(run)
    fig = new_figure(5.5 * len(windows), 4.0)
    for k, (title, lo, hi) in enumerate(windows):
        ax = fig.add_subplot(1, len(windows), k + 1)
        mask = (run.t >= lo) & (run.t <= hi)
        _per_joint(ax, run, run.tau, r"$\tau$ (N$\cdot$m)", mask)
        if run.t_connect is not None and lo <= run.t_connect <= hi:
            mark_time(ax, run.t_connect)
        ax.set_xlim(lo, hi)
        ax.set_title(f"{title}: t = {lo:.2f}–{hi:.2f} s", fontsize="medium")
        ax.legend(fontsize="small")
    fig.suptitle("Fig. 13: control torques, zoom")
    return fig
