"""``ffplan replay --html``: the recorded Meshcat scene, its animation and the static page."""

from __future__ import annotations

import re

import meshcat
import numpy as np
import pytest
import umsgpack
from meshcat.servers.tree import find_node

from ffplan.cli import main
from ffplan.viz.replay import replay_html
from ffplan.viz.run_data import load_run_data
from ffplan.viz.scene import ReplayOptions, build_scene, frame_rows
from ffplan.viz.static_page import SceneRecorder


def _record(outdir, **options):
    run = load_run_data(outdir, load_visuals=True)
    recorder = SceneRecorder()
    anim = build_scene(meshcat.Visualizer(window=recorder), run, ReplayOptions(**options))
    return run, recorder, anim


def _node(recorder, path):
    return find_node(recorder.tree, [p for p in path.split("/") if p])


def _track(clip, name):
    (track,) = [t for t in clip["tracks"] if t["name"] == f".{name}"]
    keys = track["keys"]
    return np.array([k["value"] for k in keys]), np.array([k["time"] for k in keys])


def test_frame_rows_cover_the_motion():
    t = np.linspace(0.0, 10.0, 4001)
    rows, fps = frame_rows(t, 30.0, 3000)
    assert fps == 30.0 and rows[0] == 0 and rows[-1] == t.size - 1
    assert np.all(np.diff(rows) > 0)
    rows, fps = frame_rows(t, 30.0, 101)  # long motion: fewer frames per second
    assert rows.size <= 101 and fps == pytest.approx(10.0)


@pytest.mark.slow
def test_animation_moves_the_satellite_like_the_trajectory(planar_run):
    run, recorder, anim = _record(planar_run)
    packed = umsgpack.unpackb(recorder.tree.animation)
    assert packed["type"] == "set_animation" and packed["options"]["play"] is True
    clips = {a["path"]: a["clip"] for a in packed["animations"]}
    # one clip per visual geometry of the chaser, plus the satellite triad
    assert len(clips) == len(run.chaser.visual_model.geometryObjects) + 1
    frame = clips["/meshcat/ffplan/satellite_frame"]
    pos, times = _track(frame, "position")
    quat, _ = _track(frame, "quaternion")
    assert times[-1] / frame["fps"] == pytest.approx(run.t[-1] - run.t[0], abs=1.0 / 30)
    rows, _ = frame_rows(run.t, 30.0, 3000)
    # the satellite translates and rotates as recorded in trajectory.csv
    np.testing.assert_allclose(pos[:, :2], run.base_position[rows, :2], atol=1e-9)
    yaw = 2.0 * np.arctan2(quat[:, 2], quat[:, 3])
    np.testing.assert_allclose(np.unwrap(yaw), run.att[rows], atol=1e-9)
    assert np.ptp(pos[:, 0]) > 1e-3 and np.ptp(yaw) > np.deg2rad(1.0)


@pytest.mark.slow
def test_scene_has_goal_obstacles_and_trace(planar_run):
    run, recorder, _ = _record(planar_run, trees=True)
    for path in ("ffplan/goal/end_effector", "ffplan/goal/satellite_frame",
                 "ffplan/end_effector_trace", "ffplan/system_com", "ffplan/trees/A",
                 "ffplan/trees/B", "ffplan/satellite_frame"):
        assert _node(recorder, f"meshcat/{path}").object is not None, path
    obstacles = _node(recorder, "meshcat/ffplan/obstacles")
    assert len(obstacles) == len(run.scenario.obstacles) == 1
    ghost = _node(recorder, "meshcat/ffplan/goal/ghost/visuals")
    assert len(ghost) == len(run.chaser.collision_model.geometryObjects)
    for node in ghost.values():
        props = [umsgpack.unpackb(p) for p in node.properties]
        assert any(p["property"] == "color" and p["value"][3] < 1.0 for p in props)
    goal = umsgpack.unpackb(_node(recorder, "meshcat/ffplan/goal/end_effector").transform)
    matrix = np.array(goal["matrix"]).reshape(4, 4).T  # column-major
    np.testing.assert_allclose(matrix[:3, 3], run.goal_ee)


def _self_contained(page: str) -> None:
    assert page.startswith("<!DOCTYPE html>")
    assert "MeshCat.Viewer" in page and "ffplanCommand(" in page
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", page)
    assert "<script src" not in page and "<link" not in page


@pytest.mark.slow
def test_cli_writes_a_self_contained_page(planar_run, tmp_path, capsys):
    out = tmp_path / "replay.html"
    assert main(["replay", str(planar_run), "--html", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    page = out.read_text()
    _self_contained(page)
    assert 0.8e6 < len(page) < 5e6
    assert main(["replay", str(planar_run), "--html"]) == 0  # default: OUTDIR/replay.html
    # the same scene (only meshcat's random object UUIDs differ)
    assert len((planar_run / "replay.html").read_text()) == len(page)


@pytest.mark.slow
def test_free_flyer_page(ur5_run):
    page = replay_html(ur5_run)
    _self_contained(page)
    assert len(page) < 20e6
    light = replay_html(ur5_run, ReplayOptions(collision_geometry=True))
    assert len(light) < len(page) / 3


@pytest.mark.parametrize("make", ["missing", "empty"])
def test_bad_outdir_is_one_line_exit_2(make, tmp_path, capsys):
    target = tmp_path / "x"
    if make == "empty":
        target.mkdir()
    html = tmp_path / "page.html"
    assert main(["replay", str(target), "--html", str(html)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ffplan: error:") and str(target) in err[0]
    assert not html.exists()
