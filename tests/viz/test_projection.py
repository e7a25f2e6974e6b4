"""Tree projections against the closed-form kinematics of the paper's planar chaser."""

from __future__ import annotations

import numpy as np
import pytest

from ffplan.robot import models_dir
from ffplan.scenario import load_scenario
from ffplan.viz.fig_trees import end_effector_space_figure, joint_space_figure, tree_path
from ffplan.viz.projection import edge_segments, end_effector_positions, path_to_root, split_states
from ffplan.viz.run_data import RunData, TreeData, load_chaser_of

# a tiny tree: 0 is the root, 1 and 2 its children, 3 a child of 1
THETA = np.array([[0.982, -2.608], [0.5, -2.0], [1.2, -2.2], [0.3, -1.5]])
PSI = np.array([0.0, 0.1, -0.05, 0.2])
PARENTS = np.array([-1, 0, 0, 1])
R_CM = np.array([0.055, 0.0215, 0.0])


def closed_form_base_frame(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tables I–II, in CS_s: end effector and system CoM (joint 1 at (0.4, 0) m, 0.6 m links
    with their CoM at mid-link, 60 + 4.5 + 1.5 kg)."""
    t1, t12 = theta[:, 0], theta[:, 0] + theta[:, 1]
    c1, s1, c12, s12 = np.cos(t1), np.sin(t1), np.cos(t12), np.sin(t12)
    ee = np.stack([0.4 + 0.6 * c1 + 0.6 * c12, 0.6 * s1 + 0.6 * s12], axis=1)
    com1 = np.stack([0.4 + 0.3 * c1, 0.3 * s1], axis=1)
    com2 = np.stack([0.4 + 0.6 * c1 + 0.3 * c12, 0.6 * s1 + 0.3 * s12], axis=1)
    return ee, (4.5 * com1 + 1.5 * com2) / 66.0


def closed_form_ee(theta: np.ndarray, psi: np.ndarray, r_cm: np.ndarray) -> np.ndarray:
    """End effector in CS_ine with the base placed by the fixed CoM (eq. 18)."""
    ee, com = closed_form_base_frame(theta)
    d = ee - com
    c, s = np.cos(psi), np.sin(psi)
    return r_cm[:2] + np.stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]], axis=1)


@pytest.fixture(scope="module")
def tiny_run() -> RunData:
    scenario = load_scenario(models_dir() / "scenarios" / "paper_planar.toml")
    chaser = load_chaser_of(scenario, load_visuals=False)
    states = np.zeros((4, 2 + chaser.model.nv + 1))
    states[:, :2], states[:, -1] = THETA, PSI
    t = np.linspace(0.0, 1.0, 5)
    z = np.zeros((5, 2))
    return RunData(outdir=models_dir(), summary={"planner": "birrt"}, scenario=scenario,
                   chaser=chaser, t=t, theta=np.tile(THETA[0], (5, 1)), dtheta=z, tau=z,
                   base_position=np.zeros((5, 3)), att=np.zeros(5), ee_position=np.zeros((5, 3)),
                   r_cm=R_CM, goal_ee=np.array([1.2, -0.1, 0.0]), goal_att=np.array([0.349]),
                   goal_joints=THETA[3], t_connect=0.5,
                   trees=(TreeData(states, PARENTS), TreeData(states, PARENTS)), pair=(3, 3))


def test_split_states_layout(tiny_run):
    states = tiny_run.trees[0].states
    theta, v, att = split_states(tiny_run.chaser, states)
    assert theta.shape == (4, 2) and v.shape == (4, 5) and att.shape == (4,)
    np.testing.assert_array_equal(theta, THETA)
    np.testing.assert_array_equal(att, PSI)


def test_end_effector_projection_matches_closed_form(tiny_run):
    ee = end_effector_positions(tiny_run.chaser, THETA, PSI, R_CM)
    np.testing.assert_allclose(ee[:, :2], closed_form_ee(THETA, PSI, R_CM), atol=1e-12)
    np.testing.assert_allclose(ee[:, 2], 0.0, atol=1e-12)
    # section 5: CS_ine at the satellite's start position puts the end effector at (0.7, -0.1) m
    r_cm = np.append(closed_form_base_frame(THETA[:1])[1][0], 0.0)
    start = end_effector_positions(tiny_run.chaser, THETA[:1], PSI[:1], r_cm)[0]
    assert start[:2] == pytest.approx([0.700, -0.100], abs=1e-3)


def test_edges_and_paths():
    pts = np.arange(8.0).reshape(4, 2)
    seg = edge_segments(pts, PARENTS)
    assert seg.shape == (3, 2, 2)
    np.testing.assert_array_equal(seg[:, 0], pts[[0, 0, 1]])  # parents
    np.testing.assert_array_equal(seg[:, 1], pts[[1, 2, 3]])  # children
    assert path_to_root(PARENTS, 3).tolist() == [3, 1, 0]
    with pytest.raises(ValueError, match="cycle"):
        path_to_root(np.array([1, 0]), 0)


def test_tree_paths_are_ordered_in_time(tiny_run):
    assert tree_path(tiny_run, 0).tolist() == [0, 1, 3]  # A: start → x_A
    assert tree_path(tiny_run, 1).tolist() == [3, 1, 0]  # B: x_B → goal


def _segments(fig) -> np.ndarray:
    (coll,) = fig.axes[0].collections
    return np.array([np.asarray(p) for p in coll.get_segments()])


def test_figures_draw_the_projected_edges(tiny_run):
    seg = _segments(joint_space_figure(tiny_run, 0))
    np.testing.assert_allclose(seg, edge_segments(THETA, PARENTS))
    ee = closed_form_ee(THETA, PSI, R_CM)
    fig = end_effector_space_figure(tiny_run, 0)
    np.testing.assert_allclose(_segments(fig), edge_segments(ee, PARENTS), atol=1e-12)
    # the green connecting path runs through the path vertices
    path_line = [ln for ln in fig.axes[0].lines if ln.get_label().startswith("end-effector path")]
    np.testing.assert_allclose(np.asarray(path_line[0].get_xydata()), ee[[0, 1, 3]], atol=1e-12)
