import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ffplan.cli import main

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"


def _scenario(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


BASE = PAPER.read_text()


def _replace(old: str, new: str) -> str:
    assert old in BASE
    return BASE.replace(old, new)


BAD = {
    "missing file": None,
    "malformed": "this is [not toml",
    "unknown model": _replace('model = "paper_planar_2dof"', 'model = "nope"'),
    "unknown key": _replace("k_bi = 2", "k_bi = 2\nbogus = 1"),
    "unknown section": BASE + "\n[extra]\na = 1\n",
    "wrong length": _replace("joints = [0.982, -2.608]", "joints = [0.982]"),
    "wrong type": _replace("n_vertices = 50000", 'n_vertices = "many"'),
    "start outside limits": _replace("joints = [0.982, -2.608]", "joints = [2.9, -2.608]"),
    "start in collision": _replace("center = [0.895, 0.025]", "center = [0.72, 0.2]"),
    "unreachable goal": _replace("end_effector = [1.2, -0.1]", "end_effector = [3.0, -0.1]"),
    "bad planner parameter": _replace("k_rk = 10", "k_rk = 9"),
    "positive damping": _replace("g_rrt = -5.0", "g_rrt = 5.0"),
    "missing urdf": _replace('model = "paper_planar_2dof"', 'urdf = "nowhere.urdf"'),
    "unknown planner": _replace('algorithm = "birrt"', 'algorithm = "magic"'),
    "start within the clearance": _replace("seed = 1", "seed = 1\nclearance = 0.3"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_exit_2_one_line_nothing_written(case, tmp_path, capsys):
    text = BAD[case]
    path = tmp_path / "missing.toml" if text is None else _scenario(tmp_path, text)
    out = tmp_path / "out"
    code = main(["plan", str(path), "-o", str(out), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("ffplan: error:")
    assert "Traceback" not in err[0]
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".out")] == []


def test_refuses_non_empty_outdir(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    keep = out / "mine.txt"
    keep.write_text("precious")
    code = main(["plan", str(PAPER), "-o", str(out), "--quiet", "--n-vertices", "10"])
    assert code == 2
    assert "--overwrite" in capsys.readouterr().err
    assert keep.read_text() == "precious"


def _small(tmp_path: Path) -> Path:
    text = _replace("n_vertices = 50000", "n_vertices = 3000\nbatch_size = 8")
    return _scenario(tmp_path, text)


@pytest.mark.slow
def test_small_plan_verify_and_reproducible(tmp_path, capsys):
    scen = _small(tmp_path)
    out1, out2 = tmp_path / "r1", tmp_path / "r2"
    c1 = main(["plan", str(scen), "-o", str(out1), "--quiet"])
    c2 = main(["plan", str(scen), "-o", str(out2), "--quiet"])
    assert c1 == 0 and c2 == 0  # 3000 vertices per tree and exact arrival: within tolerance
    assert (out1 / "trajectory.csv").read_bytes() == (out2 / "trajectory.csv").read_bytes()
    summary = json.loads((out1 / "summary.json").read_text())
    for key in ("success", "reason", "planner", "seed", "n_vertices", "d_ab", "n_ab",
                "planning_time_s", "total_time_s", "final_end_effector", "final_base_attitude",
                "final_end_effector_error_m", "final_base_attitude_error_deg",
                "max_abs_torque_nm", "duration_s", "collision_free", "within_joint_limits",
                "model_urdf", "joint_names", "end_effector_frame", "versions"):
        assert key in summary
    assert summary["success"] is True and summary["reason"] == ""
    assert summary["model_urdf"] == "model.urdf" and (out1 / "model.urdf").is_file()
    # the trajectory starts at the start joints at rest and the attitude starts at 0
    rows = np.loadtxt(out1 / "trajectory.csv", delimiter=",", skiprows=1)
    header = (out1 / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "theta_1", "theta_2"]
    assert np.allclose(rows[0, 1:3], [0.982, -2.608])
    assert np.allclose(rows[0, 3:5], 0.0, atol=1e-9) and np.allclose(rows[-1, 3:5], 0.0, atol=1e-9)
    capsys.readouterr()
    code = main(["verify", str(out1)])
    text = capsys.readouterr().out
    assert code == 0 and "verified: within tolerance" in text
    values = dict(line.split(": ", 1) for line in text.splitlines() if ": " in line)
    assert float(values["replay_end_effector_error_m"]) == pytest.approx(
        summary["final_end_effector_error_m"], abs=1e-9)
    assert float(values["replay_base_attitude_error_deg"]) == pytest.approx(
        summary["final_base_attitude_error_deg"], abs=1e-7)
    # the PD-tracked torque simulation keeps zero momentum and ends near the replay
    assert float(values["forward_max_momentum"]) < 1e-6
    assert float(values["forward_max_joint_tracking_error_rad"]) < 0.05


def test_python_m_ffplan_info():
    res = subprocess.run([sys.executable, "-m", "ffplan", "info", "paper_planar_2dof"],
                         capture_output=True, text=True, check=True)
    info = json.loads(res.stdout)
    assert info["total_mass_kg"] == pytest.approx(66.0)
    assert info["base_mass_kg"] == pytest.approx(60.0)
    assert info["joints"] == ["joint_1", "joint_2"]


def test_unknown_frame_lists_frames(capsys):
    code = main(["info", "paper_planar_2dof", "--end-effector", "tool0"])
    err = capsys.readouterr().err
    assert code == 2 and "unknown frame 'tool0'" in err and "end_effector" in err
