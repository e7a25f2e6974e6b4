"""Small 3D plans through the CLI, checked by ``ffplan verify``: the bundled UR5 capture and a
third arm (z1) composed on a satellite by ``ffplan compose``, with a mesh obstacle."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from tests.meshes import CUBE_OBJ

from ffplan.cli import main

ROOT = Path(__file__).resolve().parents[2]
UR5 = ROOT / "models" / "scenarios" / "ur5_capture.toml"



def _values(text: str) -> dict[str, str]:
    return dict(line.split(": ", 1) for line in text.splitlines() if ": " in line)


def _plan_and_verify(scenario: Path, out: Path, capsys: pytest.CaptureFixture[str],
                     *extra: str) -> dict:
    code = main(["plan", str(scenario), "-o", str(out), "--quiet", *extra])
    summary = json.loads((out / "summary.json").read_text())
    assert code == 0 and summary["success"] is True, summary["reason"]
    capsys.readouterr()
    v_code = main(["verify", str(out)])
    values = _values(capsys.readouterr().out)
    # an independent replay of trajectory.csv agrees with what plan reported
    assert float(values["replay_end_effector_error_m"]) == pytest.approx(
        summary["final_end_effector_error_m"], abs=1e-7)
    assert float(values["replay_base_attitude_error_deg"]) == pytest.approx(
        summary["final_base_attitude_error_deg"], abs=1e-5)
    assert values["collision_free"] == "True" and summary["collision_free"]
    assert float(values["forward_max_momentum"]) < 1e-6  # zero momentum under the torques
    assert v_code == 0  # verify re-simulates trajectory.csv within the tolerances
    return summary


@pytest.mark.slow
def test_ur5_capture_small(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ur5"
    summary = _plan_and_verify(UR5, out, capsys, "--n-vertices", "400")
    assert summary["end_effector_frame"] == "tool0"
    assert summary["joint_names"][0] == "shoulder_pan_joint" and len(summary["joint_names"]) == 6
    assert summary["model_urdf"] == "model.urdf"
    assert summary["model_source"] == {"model": "ur5_chaser", "base_mass": 100.0,
                                       "base_inertia": [16.67, 16.67, 16.67]}
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[-7:] == ["base_qx", "base_qy", "base_qz", "base_qw", "ee_x", "ee_y", "ee_z"]
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.allclose(np.linalg.norm(rows[:, -7:-3], axis=1), 1.0)


@pytest.mark.slow
def test_composed_third_arm_plans(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    urdf = tmp_path / "z1_chaser.urdf"
    assert main(["compose", "--arm", "z1", "--satellite-mass", "40", "-o", str(urdf),
                 "--mount", "0.5", "0", "0", "0", "1.5708", "0"]) == 0
    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    start = [0.0, 1.0, -1.0, 0.0, 0.0, 0.0]
    goal = [0.5, 1.4, -1.3, 0.3, 0.2, 0.0]
    scenario = tmp_path / "z1.toml"
    scenario.write_text(f"""
name = "z1_small"
[robot]
urdf = "{urdf.name}"
base = "free-flyer"
end_effector = "gripperMover"
[start]
joints = {start}
base_attitude = [0.0, 0.0, 0.0]
[goal]
joints = {goal}
base_attitude = [0.02, 0.0, 0.0]
[tolerance]
end_effector = 0.01
base_attitude = 0.5
[[obstacles]]
shape = "mesh"
file = "cube.obj"
scale = [0.3, 0.3, 0.3]
center = [1.4, 0.6, 0.0]
[[obstacles]]
shape = "sphere"
radius = 0.1
center = [1.3, -0.6, 0.2]
[planner]
n_vertices = 300
u_rrt = 0.05
g_rrt = -0.1
control_subset = 8
""")
    summary = _plan_and_verify(scenario, tmp_path / "z1", capsys)
    assert summary["end_effector_frame"] == "gripperMover"
    assert len(summary["joint_names"]) == 6


def test_unstable_damping_gain_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                          ) -> None:
    text = UR5.read_text().replace("g_rrt = -2.0", "g_rrt = -5.0")
    scenario = tmp_path / "ur5_paper_gain.toml"
    scenario.write_text(text)
    out = tmp_path / "out"
    assert main(["plan", str(scenario), "-o", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "[planner] g_rrt" in err[0] and "unstable" in err[0]
    assert not out.exists()
