"""The paper's figures (section 5, Figs. 3–13) for a run directory, as matplotlib Figures."""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.figure import Figure

from ffplan.viz.fig_motion import (
    end_effector_figure,
    joints_figure,
    path_attitude_figure,
    torque_zoom_figure,
    torques_figure,
    velocities_figure,
)
from ffplan.viz.fig_snapshots import snapshots_figure
from ffplan.viz.fig_trees import end_effector_space_figure, joint_space_figure
from ffplan.viz.run_data import RunData


def paper_figures(run: RunData, compare: Sequence[RunData] = ()) -> dict[str, Figure]:
    """Figures 3–13 of the paper for a run, keyed by file stem (``fig03_tree_a_joints``, ...).

    Planar runs get all of them. 3D runs get the end-effector-space trees (XY and XZ), joints,
    end effector, path and attitude (ZYX), snapshots, joint rates and torques; the joint-space
    tree plots (Figs. 3, 5) need a 2-joint arm. Runs without trees (APF, or no trees.npz) skip
    Figs. 3–6.

    Args:
        run: the run to draw.
        compare: other runs of the same scenario overlaid on Figs. 7–9 (e.g. rrt, apf).
    """
    runs = [run, *compare]
    figs: dict[str, Figure] = {}
    trees = () if run.summary.get("planner") == "apf" else run.trees  # APF stores a path
    for which, name in enumerate("ab"[: len(trees)]):
        if which >= len(run.pair) or run.pair[which] < 0:
            continue
        number = 3 + 2 * which
        if run.n_joints == 2:
            figs[f"fig{number:02d}_tree_{name}_joints"] = joint_space_figure(run, which)
        figs[f"fig{number + 1:02d}_tree_{name}_end_effector"] = end_effector_space_figure(
            run, which)
    figs["fig07_joints"] = joints_figure(runs)
    figs["fig08_end_effector"] = end_effector_figure(runs)
    figs["fig09_path_attitude"] = path_attitude_figure(runs)
    figs["fig10_snapshots"] = snapshots_figure(run)
    figs["fig11_joint_velocities"] = velocities_figure(run)
    figs["fig12_torques"] = torques_figure(run)
    figs["fig13_torques_zoom"] = torque_zoom_figure(run)
    return dict(sorted(figs.items()))
