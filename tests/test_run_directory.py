"""Self-contained run directories: model.urdf with the overrides, mesh copies, moved elsewhere.

And the other side of it: a crafted run directory cannot make verify, replay or figures read a
file outside it (issue 13: ``file = "/etc/passwd"`` once landed in the shareable page).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from tests.meshes import CUBE_OBJ, TRIANGLE_OBJ

from ffplan.cli import main
from ffplan.robot import load_chaser
from ffplan.robot.chaser import root_joint
from ffplan.run.plan import plan
from ffplan.run.rundir import write_run
from ffplan.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
URDF = (ROOT / "models" / "paper_planar_2dof.urdf").read_text()
SCENARIO = """
name = "custom_planar"
[robot]
urdf = "models/arm.urdf"          # not named *planar*: the base kind comes from its joints
base_mass = 45.0
base_inertia = 1.2
base_mass_scale = 1.5
[start]
joints = [0.982, -2.608]
base_attitude = [0.0]
[goal]
joints = [0.9, -2.4]
base_attitude = [0.01]
[tolerance]
end_effector = 0.05
base_attitude = 5.0
[[obstacles]]
shape = "mesh"
file = "meshes_in/cube.obj"
scale = [0.1, 0.1, 1.0]
center = [2.0, 1.0]
[planner]
n_vertices = 40
batch_size = 8
exact_arrival = false
"""


@pytest.fixture(scope="module")
def source(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A scenario with a custom URDF (a relative visual mesh), overrides and a mesh obstacle."""
    base = tmp_path_factory.mktemp("source")
    (base / "models" / "parts").mkdir(parents=True)
    (base / "models" / "parts" / "tri.obj").write_text(TRIANGLE_OBJ)
    visual = '<visual>\n      <geometry><box size="0.5 0.5 0.1"/></geometry>'
    assert visual in URDF
    (base / "models" / "arm.urdf").write_text(URDF.replace(
        visual, '<visual>\n      <geometry><mesh filename="parts/tri.obj"/></geometry>', 1))
    (base / "meshes_in").mkdir()
    (base / "meshes_in" / "cube.obj").write_text(CUBE_OBJ)
    (base / "s.toml").write_text(SCENARIO)
    return base


@pytest.fixture(scope="module")
def run(source: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    outcome = plan(load_scenario(source / "s.toml"), n_threads=1)
    return write_run(outcome, tmp_path_factory.mktemp("runs") / "run")


def test_model_urdf_is_the_planned_model(run: Path, source: Path) -> None:
    summary = json.loads((run / "summary.json").read_text())
    assert summary["model_urdf"] == "model.urdf" and summary["base"] == "planar"
    assert summary["model_source"]["base_mass_scale"] == 1.5
    planned = load_chaser(source / "models" / "arm.urdf", load_visuals=False)
    from ffplan.robot.chaser import apply_base_overrides

    apply_base_overrides(planned, 45.0, 1.2, 1.5)
    copy = pin.buildModelFromUrdf(str(run / "model.urdf"), root_joint("planar"))
    assert copy.inertias[1].mass == pytest.approx(67.5)
    assert copy.inertias[1].inertia[2, 2] == pytest.approx(1.8)
    for j in range(1, copy.njoints):
        assert copy.inertias[j].isApprox(planned.model.inertias[j], 1e-12)
    # the resolved scenario names the copies, relative to the run directory, no overrides
    text = (run / "scenario.toml").read_text()
    assert 'urdf = "model.urdf"' in text and "base_mass" not in text
    assert sorted(p.name for p in (run / "meshes").iterdir()) == ["001_tri.obj",
                                                                   "obstacle_1_cube.obj"]
    assert 'filename="meshes/001_tri.obj"' in (run / "model.urdf").read_text()


@pytest.mark.slow
def test_a_run_directory_copied_elsewhere_verifies_replays_and_draws(
        run: Path, source: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    # 40 vertices without exact arrival may miss the tolerance: verify says what plan said
    expected = 0 if json.loads((run / "summary.json").read_text())["success"] else 1
    assert main(["verify", str(run), "--no-forward"]) == expected
    original = capsys.readouterr().out
    moved = tmp_path / "elsewhere" / "run"
    shutil.copytree(run, moved)
    hidden = source.with_name(source.name + "-gone")
    source.rename(hidden)  # the scenario, URDF and meshes it was planned from are gone
    monkeypatch.chdir(tmp_path)
    try:
        assert main(["verify", str(moved), "--no-forward"]) == expected
        assert capsys.readouterr().out == original
        assert main(["replay", str(moved), "--html"]) == 0
        page = (moved / "replay.html").read_text()
        assert len(page) > 100_000
        assert main(["figures", str(moved), "--paper-figs", "7"]) == 0
        assert (moved / "figures" / "fig07_joints.png").is_file()
    finally:
        hidden.rename(source)


def _crafted(run: Path, tmp_path: Path, edit: str, new: str, *, urdf: bool = False) -> Path:
    crafted = tmp_path / "crafted"
    shutil.copytree(run, crafted)
    target = crafted / ("model.urdf" if urdf else "scenario.toml")
    text = target.read_text()
    assert edit in text
    target.write_text(text.replace(edit, new))
    return crafted


SECRET = "-----BEGIN OPENSSH PRIVATE KEY----- not a mesh"


@pytest.mark.parametrize("edit, new, urdf, expect", [
    ('file = "meshes/obstacle_1_cube.obj"', 'file = "/etc/passwd"', False, "outside"),
    ('file = "meshes/obstacle_1_cube.obj"', 'file = "../secret/id_ed25519.obj"', False, "outside"),
    ('file = "meshes/obstacle_1_cube.obj"', 'file = "meshes/key.obj"', False, "mesh"),
    ('urdf = "model.urdf"', 'urdf = "../secret/arm.urdf"', False, "outside"),
    ('filename="meshes/001_tri.obj"', 'filename="/etc/passwd"', True, "outside"),
    ('filename="meshes/001_tri.obj"', 'filename="../secret/id_ed25519.obj"', True, "outside"),
    ('filename="meshes/001_tri.obj"', 'filename="meshes/key.txt"', True, "STL"),
])
@pytest.mark.parametrize("command", ["replay-html", "verify", "figures"])
def test_a_crafted_run_directory_reads_nothing_outside(
        run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], edit: str, new: str,
        urdf: bool, expect: str, command: str) -> None:
    (tmp_path / "secret").mkdir()
    for name in ("id_ed25519.obj", "arm.urdf"):
        (tmp_path / "secret" / name).write_text(SECRET)
    crafted = _crafted(run, tmp_path, edit, new, urdf=urdf)
    for name in ("key.obj", "key.txt"):
        (crafted / "meshes" / name).write_text(SECRET)
    argv = {"replay-html": ["replay", str(crafted), "--html"], "verify": ["verify", str(crafted)],
            "figures": ["figures", str(crafted)]}[command]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expect in err[0]
    assert not (crafted / "replay.html").exists() and not (crafted / "figures").exists()


@pytest.mark.parametrize("content, expect", [
    ("t,theta_1,theta_2\n", "not an ffplan trajectory"),
    ("a,b,c\n1,2,3\n4,5,6\n", "not an ffplan trajectory"),
    ("t,x\n0,1\n1,2\n", "missing columns"),
    ("t,theta_1\n0,1,2\n1\n", "not a readable run directory"),
    ("t,theta_1\n0,nan\n1,2\n", "not finite"),
])
@pytest.mark.parametrize("command", ["verify", "figures", "replay-html"])
def test_header_only_or_foreign_trajectory(run: Path, tmp_path: Path, content: str, expect: str,
                                           command: str, capsys: pytest.CaptureFixture[str]
                                           ) -> None:
    crafted = tmp_path / "run"
    shutil.copytree(run, crafted)
    (crafted / "trajectory.csv").write_text(content)
    argv = {"replay-html": ["replay", str(crafted), "--html"], "verify": ["verify", str(crafted)],
            "figures": ["figures", str(crafted)]}[command]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expect in err[0], err


@pytest.mark.parametrize("content", ["[]", "{", ""])
def test_summary_that_is_not_an_object(run: Path, tmp_path: Path, content: str,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    crafted = tmp_path / "run"
    shutil.copytree(run, crafted)
    (crafted / "summary.json").write_text(content)
    assert main(["verify", str(crafted)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_base_kind_from_structure_not_name(source: Path) -> None:
    chaser = load_chaser(source / "models" / "arm.urdf", load_visuals=False)
    assert chaser.base == "planar"
    ur5 = (ROOT / "models" / "ur5_chaser.urdf").read_text()
    named = source / "models" / "planar_looking_ur5.urdf"
    named.write_text(ur5)
    try:
        assert load_chaser(named, load_visuals=False).base == "free-flyer"
    finally:
        named.unlink()


def test_planar_goal_attitude_past_a_turn_is_wrapped(source: Path) -> None:
    path = source / "wrap.toml"
    path.write_text(SCENARIO.replace("base_attitude = [0.01]",
                                     f"base_attitude = [{2 * np.pi + 0.01!r}]"))
    try:
        assert load_scenario(path).goal_attitude[0] == pytest.approx(0.01, abs=1e-12)
    finally:
        path.unlink()


def test_mass_case_figures_read_no_urdf_outside_the_run(
        run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """summary.json's model_source names the URDF planned from, outside the run directory:
    figures 16-18 once loaded it (and its meshes) to label the nominal case (issue 20, item 7)."""
    import ffplan.viz.fig_cases as fig_cases

    source = json.loads((run / "summary.json").read_text())["model_source"]["model"]
    assert not Path(source).resolve().is_relative_to(run.resolve())  # the planned-from URDF
    loaded: list[str] = []
    real = fig_cases.load_chaser

    def recording(name: object, **kwargs: object) -> object:
        loaded.append(str(name))
        return real(name, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(fig_cases, "load_chaser", recording)
    copy = tmp_path / "copy"
    shutil.copytree(run, copy)
    urdf = (copy / "model.urdf").read_text()
    assert urdf.count('<mass value="67.5"') == 1
    (copy / "model.urdf").write_text(urdf.replace('<mass value="67.5"', '<mass value="90.0"'))
    assert main(["figures", str(run), "--paper-figs", "16", "--compare", str(copy)]) == 0
    assert (run / "figures" / "fig16_joints.png").is_file()
    assert source not in loaded
    assert all(any(Path(p).resolve().is_relative_to(d.resolve()) for d in (run, copy))
               for p in loaded)
