"""The attitude-steering suite (models/scenarios/suite/*.toml): every file loads, its start and
goal are valid, its header states its straight-path gap as ``ffplan info --gap`` computes it,
and the suite covers what it is meant to (robots, gaps, axes, blocked straight paths)."""

from __future__ import annotations

import re
import tomllib
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from ffplan.optimize.gap import straight_path_report
from ffplan.robot import load_chaser
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import Problem, load_problem

SUITE = Path(__file__).resolve().parent.parent / "models" / "scenarios" / "suite"
FILES = sorted(SUITE.glob("*.toml"))
GAP_LINE = re.compile(r"^# straight-path gap: (?P<gap>[0-9]+\.[0-9]{2}) deg", re.MULTILINE)
CLEARANCE = 0.005  # m, the planning clearance
JOINT_MARGIN = 0.05  # rad inside the limits at start and goal


@cache
def loaded(path: Path) -> tuple[Problem, dict[str, object], dict[str, object]]:
    problem = load_problem(load_scenario(path))
    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    return problem, straight_path_report(problem), raw


def is_3d(path: Path) -> bool:
    return loaded(path)[0].chaser.base != "planar"


def test_the_suite_exists() -> None:
    assert len(FILES) >= 12, FILES


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_suite_file_loads_with_valid_start_and_goal(path: Path) -> None:
    problem, _, raw = loaded(path)  # load_problem: limits, collisions, clearance, damping
    chaser = problem.chaser
    lo, hi = chaser.lower_limits, chaser.upper_limits
    for theta in (problem.start_joints, problem.goal_joints):
        assert np.all(theta - lo >= JOINT_MARGIN) and np.all(hi - theta >= JOINT_MARGIN)
    from ffplan.dynamics.state import configuration as _configuration

    for theta, att in ((problem.start_joints, problem.start_att),
                       (problem.goal_joints, problem.goal_att)):
        q = _configuration(chaser, theta, att, problem.r_cm)
        assert problem.scene.colliding_pairs(q) == []
        ids = set(problem.scene.obstacle_ids)
        d = [d for a, b, d, _, _ in problem.scene.pair_distances(q) if a in ids or b in ids]
        assert min(d) >= CLEARANCE
    assert raw["planner"]["algorithm"] == "optimize"
    assert 0.0 < raw["trajectory"]["duration"]
    effort = chaser.model.effortLimit[chaser.nv_base:]
    assert raw["limits"]["torque"] == pytest.approx(list(effort))
    if chaser.base != "planar":
        assert 3000 <= raw["planner"]["n_vertices"] <= 5000
        assert raw["planner"]["control_subset"] == {6: 8, 7: 16}[chaser.n_joints]
        assert "base_mass" in raw["robot"] and "base_inertia" in raw["robot"]


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_header_states_the_straight_path_gap(path: Path) -> None:
    _, report, _ = loaded(path)
    found = GAP_LINE.search(path.read_text(encoding="utf-8"))
    assert found is not None, f"{path.name}: no '# straight-path gap: X.XX deg' line"
    assert float(found.group("gap")) == pytest.approx(report["straight_path_gap_deg"], abs=0.01)


def test_the_suite_covers_robots_gaps_and_blocked_paths() -> None:
    tasks_3d = [p for p in FILES if is_3d(p)]
    assert len(tasks_3d) >= 10
    robots = {loaded(p)[2]["robot"]["model"] for p in tasks_3d}
    assert {"ur5_chaser", "panda_chaser", "xarm7_chaser", "ur10_chaser", "z1_chaser"} <= robots
    gaps = [float(loaded(p)[1]["straight_path_gap_deg"]) for p in tasks_3d]
    assert min(gaps) <= 1.0 + 1e-6 and max(gaps) >= 30.0
    assert all(1.0 - 1e-6 <= g <= 45.0 + 1e-6 for g in gaps), gaps
    large = [p.stem for p, g in zip(tasks_3d, gaps, strict=True) if g >= 20.0 - 1e-6]
    assert {loaded(SUITE / f"{t}.toml")[2]["robot"]["model"] for t in large} >= {
        "ur10_chaser", "z1_chaser"}, large
    assert any(float(loaded(SUITE / f"{t}.toml")[1]["straight_path_min_clearance_m"])
               < CLEARANCE for t in large), large  # a large gap with a blocked straight path
    travel = [float(np.linalg.norm(loaded(p)[0].goal_ee - first_ee(loaded(p)[0])))
              for p in tasks_3d]
    assert all(0.15 - 1e-9 <= t <= 0.8 for t in travel), travel
    blocked = [p.stem for p in tasks_3d
               if float(loaded(p)[1]["straight_path_min_clearance_m"]) < CLEARANCE]
    assert len(blocked) >= 3, blocked
    with_attitude = [p for p in tasks_3d if "end_effector_attitude" in loaded(p)[2]["goal"]]
    assert 0 < len(with_attitude) < len(tasks_3d)
    masses = {loaded(p)[2]["robot"]["base_mass"] for p in tasks_3d}
    assert len(masses) >= 4


def test_four_planar_tasks_turn_40_to_180_degrees() -> None:
    planar = [p for p in FILES if not is_3d(p)]
    turns = sorted(round(float(loaded(p)[1]["start_goal_attitude_deg"]), 6) for p in planar)
    assert turns == [40.0, 90.0, 135.0, 180.0]
    gaps = {p.stem: float(loaded(p)[1]["straight_path_gap_deg"]) for p in planar}
    assert gaps["planar_turn_180"] > 180.0  # the loops must turn it by more than a half turn
    assert all(loaded(p)[2]["robot"]["model"] == "paper_planar_2dof" for p in planar)


@pytest.mark.parametrize(("name", "dof", "frame", "mass"), [
    ("xarm7_chaser", 7, "link_eef", 90.0 + 11.31706),
    ("ur10_chaser", 6, "tool0", 260.0 + 32.7),
    ("z1_chaser", 6, "gripperStator", 40.0 + 5.221),
])
def test_the_bundled_chasers_of_the_suite(name: str, dof: int, frame: str, mass: float) -> None:
    chaser = load_chaser(name, load_visuals=False)
    assert chaser.n_joints == dof and chaser.end_effector_frame == frame
    assert chaser.total_mass == pytest.approx(mass, abs=1e-4)
    meshes = [o.meshPath for o in chaser.collision_model.geometryObjects if o.meshPath]
    files = [m for m in meshes if m not in {"BOX", "CYLINDER", "SPHERE", "CAPSULE"}]
    assert files and all(Path(m).is_file() for m in files)  # the Z1 has primitives too


def first_ee(problem: Problem) -> np.ndarray:
    """The start end-effector position in CS_ine (the base at its start attitude)."""
    from ffplan.bases.rotations import quat_to_matrix
    from ffplan.robot.ik import end_effector_pose

    return end_effector_pose(problem.chaser, problem.start_joints,
                             quat_to_matrix(problem.start_att), problem.r_cm)[0]
