"""A capture run's replay and figures: the target moves, the end effector meets its grasp frame."""

from __future__ import annotations

import meshcat
import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from meshcat.servers.tree import find_node

from ffplan.cli import main
from ffplan.robot import models_dir
from ffplan.run.plan import plan
from ffplan.run.rundir import write_run
from ffplan.scenario import load_scenario
from ffplan.viz.fig_capture import end_effector_motion, relative_motion
from ffplan.viz.figures import figure_numbers, paper_figures
from ffplan.viz.run_data import load_run_data
from ffplan.viz.scene import build_scene, frame_rows
from ffplan.viz.static_page import SceneRecorder
from ffplan.viz.target_scene import obstacle_node

TARGET_BODY = "/meshcat/ffplan/obstacles/02_target_body"
GRASP = "/meshcat/ffplan/target/grasp_frame"


def _record(outdir):
    run = load_run_data(outdir, load_visuals=True)
    recorder = SceneRecorder()
    build_scene(meshcat.Visualizer(window=recorder), run)
    packed = umsgpack.unpackb(recorder.tree.animation)
    return run, recorder, {a["path"]: a["clip"] for a in packed["animations"]}


def _node(recorder, path):
    return find_node(recorder.tree, [p for p in path.split("/") if p])


def _transform(node):
    return np.array(umsgpack.unpackb(node.transform)["matrix"]).reshape(4, 4).T  # column-major


def _track(clip, name):
    (track,) = [t for t in clip["tracks"] if t["name"] == f".{name}"]
    return np.array([k["value"] for k in track["keys"]])


def _yaw(quat_xyzw):
    return np.unwrap(2.0 * np.arctan2(quat_xyzw[:, 2], quat_xyzw[:, 3]))


@pytest.fixture(scope="module")
def recorded(capture_run):
    return _record(capture_run)


def test_obstacle_on_the_target_moves_with_the_target(recorded, capture_run):
    run, recorder, clips = recorded
    # the motion read afresh from the scenario file, not the replay's own
    motion = load_scenario(capture_run / "scenario.toml").target.motion()
    ob = run.scenario.obstacles[1]
    assert ob.on_target and ob.name == "target_body"
    rows, _ = frame_rows(run.t, 30.0, 3000)
    t = run.t[rows]
    p, R = motion.pose(t)
    expected = [pin.SE3(Rk, pk) * ob.placement() for pk, Rk in zip(p, R, strict=True)]
    pos, quat = _track(clips[TARGET_BODY], "position"), _track(clips[TARGET_BODY], "quaternion")
    assert pos.shape == (rows.size, 3)
    np.testing.assert_allclose(pos, [M.translation for M in expected], atol=1e-12)
    yaw_expected = np.unwrap([np.arctan2(M.rotation[1, 0], M.rotation[0, 0]) for M in expected])
    np.testing.assert_allclose(_yaw(quat), yaw_expected, atol=1e-9)
    # 2 deg/s for 20 s: the body turns 40° across the frames (its centre is the spin's)
    assert np.ptp(_yaw(quat)) == pytest.approx(np.deg2rad(40.0), abs=np.deg2rad(0.1))
    # before the animation runs, the body is where the target is at t = 0
    start = _transform(_node(recorder, TARGET_BODY))
    np.testing.assert_allclose(start, expected[0].homogeneous, atol=1e-12)


def test_still_obstacle_stays(recorded):
    run, recorder, clips = recorded
    still = run.scenario.obstacles[0]
    assert not still.on_target
    path = f"/meshcat/ffplan/{obstacle_node(0, still)}"
    assert path not in clips
    np.testing.assert_allclose(_transform(_node(recorder, path))[:3, 3], still.center)


def test_grasp_triad_meets_the_end_effector_at_capture(recorded):
    run, recorder, clips = recorded
    for name in ("grasp_frame", "body_frame", "grasp_trace"):
        assert _node(recorder, f"/meshcat/ffplan/target/{name}").object is not None, name
    capture = run.capture
    pos = _track(clips[GRASP], "position")
    rows, _ = frame_rows(run.t, 30.0, 3000)
    p_g, _ = capture.grasp.pose(run.t[rows])
    np.testing.assert_allclose(pos, p_g, atol=1e-12)
    # the grasp point circles 0.3 m about the still CoM: it travels, and at t_c the end
    # effector (trajectory.csv's last row, the last frame) is on it
    assert np.linalg.norm(pos[-1] - pos[0]) > 0.1
    assert rows[-1] == run.t.size - 1 and run.t[-1] == pytest.approx(capture.t_c)
    np.testing.assert_allclose(pos[-1, :2], run.ee_position[-1, :2], atol=1e-9)


@pytest.mark.slow
def test_a_run_without_target_has_no_target_nodes(planar_run):
    run, recorder, clips = _record(planar_run)
    assert run.capture is None
    assert "target" not in _node(recorder, "/meshcat/ffplan")
    assert not [p for p in clips if "/obstacles/" in p]
    assert len(clips) == len(run.chaser.visual_model.geometryObjects) + 1


def test_end_effector_velocity_against_central_differences(capture_run):
    run = load_run_data(capture_run)
    v = end_effector_motion(run)[0][:, :3]
    fd = (run.ee_position[2:] - run.ee_position[:-2]) / (run.t[2:] - run.t[:-2])[:, None]
    scale = np.abs(v).max()
    assert scale > 0.05  # the arm moves
    assert np.abs(fd - v[1:-1]).max() < 1e-5 * scale  # O(h²) at h = 2.5 ms


def test_relative_motion_at_capture_is_the_summarys(capture_run):
    run = load_run_data(capture_run)
    report = run.summary.capture
    rel = relative_motion(run, run.capture)
    assert rel.t[-1] == pytest.approx(report.t_c_s) and not rel.match_attitude
    assert rel.distance_m[-1] == pytest.approx(report.relative_position_m, abs=1e-10)
    assert rel.speed_m_s[-1] == pytest.approx(report.relative_velocity_m_s, abs=1e-10)
    assert rel.angular_speed_deg_s[-1] == pytest.approx(
        report.relative_angular_velocity_deg_s, rel=1e-9)
    np.testing.assert_allclose(rel.grasp_position[-1, :2], report.grasp_position, atol=1e-12)
    # far at the start (the chaser at rest, the grasp point moving at 0.3 m · 2 deg/s)
    assert rel.distance_m[0] > 0.3
    assert rel.speed_m_s[0] == pytest.approx(0.3 * np.deg2rad(2.0), rel=1e-9)


def test_capture_figures(capture_run):
    run = load_run_data(capture_run)
    figs = paper_figures(run)
    assert {"fig19_capture_end_effector", "fig20_capture_relative", "fig07_joints"} <= set(figs)
    position = figs["fig19_capture_end_effector"].axes
    assert [ax.get_ylabel() for ax in position] == ["X (m)", "Y (m)"]
    rel = relative_motion(run, run.capture)
    for a, ax in enumerate(position):
        ee, grasp = (ln for ln in ax.lines if ln.get_label() in ("end effector", "grasp frame"))
        np.testing.assert_array_equal(ee.get_ydata(), run.ee_position[:, a])
        np.testing.assert_array_equal(grasp.get_ydata(), rel.grasp_position[:, a])
    # distance over time and against t_c − t, then speed over time and against t_c − t
    relative = figs["fig20_capture_relative"].axes
    assert len(relative) == 4
    distance = relative[0]
    assert distance.get_yscale() == "log"
    (curve,) = [ln for ln in distance.lines if ln.get_label() == "relative distance"]
    assert curve.get_ydata()[-1] == pytest.approx(run.summary.capture.relative_position_m,
                                                  abs=1e-10)
    (t_c,) = [ln for ln in distance.lines if ln.get_label() == "$t_c$"]
    assert t_c.get_xdata()[0] == pytest.approx(20.0)
    (tol,) = [ln for ln in distance.lines if ln.get_label() == "capture tolerance"]
    assert tol.get_ydata()[0] == pytest.approx(run.capture.tolerances.position_m)
    assert relative[1].get_xscale() == "log" and relative[1].get_yscale() == "log"
    assert relative[2].get_ylabel() == r"$|v_{ee} - v_g|$ (m/s)"


def test_cli_writes_the_capture_figures(capture_run, capsys):
    assert main(["figures", str(capture_run), "--paper-figs", "19-20"]) == 0
    printed = capsys.readouterr().out.split()
    assert [p.rsplit("/", 1)[-1] for p in printed] == [
        "fig19_capture_end_effector.png", "fig20_capture_relative.png"]
    for path in printed:
        assert (capture_run / "figures" / path.rsplit("/", 1)[-1]).stat().st_size > 10_000


def test_capture_figure_numbers(planar_run):
    assert figure_numbers("19-20") == [19, 20]
    assert figure_numbers("3-13,19-20") == [*range(3, 14), 19, 20]
    with pytest.raises(ValueError, match="19-20 \\(a capture run\\)"):
        figure_numbers("21")
    # a run without a target has no Figs. 19-20
    assert paper_figures(load_run_data(planar_run), numbers=[19, 20]) == {}


def test_path_figure_draws_the_target_body_where_it_is_at_capture(capture_run):
    run = load_run_data(capture_run)
    t_c = run.capture.t_c
    (p,), (R,) = run.capture.motion.pose(t_c)
    still, riding = run.obstacles_at(t_c)
    assert still == run.scenario.obstacles[0]  # the still one as it is
    assert not riding.on_target
    np.testing.assert_allclose(riding.center, p, atol=1e-12)  # the body's centre is the CoM
    np.testing.assert_allclose(riding.rotation, R, atol=1e-12)
    path = paper_figures(run, numbers=[9])["fig09_path_attitude"].axes[0]
    boxes = sorted((*np.round(0.5 * (xy.min(axis=0) + xy.max(axis=0)), 9),
                    *np.round(np.ptp(xy, axis=0), 9))
                   for xy in (patch.get_xy() for patch in path.patches))
    # the still 0.1 m square, and the 0.3 m square about (1.5, -0.1), level at t_c
    assert boxes == [(0.895, 0.025, 0.1, 0.1), (1.5, -0.1, 0.3, 0.3)]


@pytest.mark.slow
def test_a_3d_capture_with_the_attitude_matched(tmp_path):
    scenario = load_scenario(models_dir() / "scenarios" / "capture" / "ur5_spin_3.toml")
    outdir = write_run(plan(scenario, n_threads=1), tmp_path / "ur5")
    run, _, clips = _record(outdir)
    report = run.summary.capture
    rel = relative_motion(run, run.capture)
    assert rel.match_attitude and report.relative_attitude_deg is not None
    assert rel.distance_m[-1] == pytest.approx(report.relative_position_m, abs=1e-10)
    assert rel.attitude_deg[-1] == pytest.approx(report.relative_attitude_deg, abs=1e-9)
    assert rel.angular_speed_deg_s[-1] == pytest.approx(
        report.relative_angular_velocity_deg_s, abs=1e-9)
    assert rel.attitude_deg[0] > 1.0  # the frames start apart
    relative = paper_figures(run, numbers=[20])["fig20_capture_relative"].axes
    assert len(relative) == 8  # distance, speed, attitude, angular speed: over t and t_c − t
    # the grasp triad's orientation at the frames is the grasp frame's
    rows, _ = frame_rows(run.t, 30.0, 3000)
    _, R_g = run.capture.grasp.pose(run.t[rows])
    quat = _track(clips[GRASP], "quaternion")
    expected = np.array([pin.Quaternion(R).coeffs() for R in R_g])  # x, y, z, w
    sign = np.sign(np.sum(quat * expected, axis=1))[:, None]
    np.testing.assert_allclose(quat, sign * expected, atol=1e-9)
    # it turns with the target (3 deg/s for 10 s)
    turned = np.degrees(np.linalg.norm(pin.log3(R_g[0].T @ R_g[-1])))
    assert turned == pytest.approx(3.0 * (run.t[-1] - run.t[0]), rel=1e-6)
