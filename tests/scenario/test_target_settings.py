"""`[target]`, `[goal] capture_time`, `[tolerance] capture_*`, `[[obstacles]] on` (issue 25).

A planar target spins about z at its constant rate; a 3D one may tumble (an inertia tensor).
Every bad input is one ScenarioError naming the section and key; the scenario as run reads
back the same; a capture scenario becomes a task whose end-effector goal is the grasp frame at
the capture time.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import tomli_w

from ffplan.errors import InfeasibleStartError, ScenarioError, UnreachableGoalError
from ffplan.robot.ik import end_effector_pose
from ffplan.scenario import parse_scenario, scenario_toml
from ffplan.scenario.problem import load_problem

SPIN = math.radians(2.0)  # rad/s
T_C = 20.0  # s
#: the target's yaw at t = 0: the grasp offset points along −x at t_c
YAW0 = -SPIN * T_C


def planar() -> dict[str, Any]:
    """The paper's planar chaser; a target spinning at 2°/s whose grasp point is at the paper's
    goal (1.2, −0.1) m at t_c."""
    return {
        "robot": {"model": "paper_planar_2dof"},
        "start": {"joints": [0.982, -2.608], "base_attitude": [0.0]},
        "goal": {"capture_time": T_C, "base_attitude": [0.349]},
        "target": {"position": [1.5, -0.1], "attitude": [YAW0], "angular_velocity": [SPIN],
                   "grasp_position": [-0.3, 0.0], "mass": 50.0},
        "obstacles": [{"shape": "box", "center": [0.895, 0.025], "size": [0.1, 0.1]},
                      {"name": "target_body", "on": "target", "center": [0.0, 0.0],
                       "size": [0.4, 0.4]}],
        "planner": {"algorithm": "optimize"},
    }


ROLL0 = -math.radians(3.0) * 10.0  # the UR5 target's roll at t = 0: level at t_c = 10 s


def ur5() -> dict[str, Any]:
    """models/scenarios/ur5_capture.toml's chaser; its target spins at 3°/s about x and is
    where ur5_capture's target is at t_c = 10 s, the grasp frame at its goal pose."""
    return {
        "robot": {"model": "ur5_chaser", "base_mass": 100.0,
                  "base_inertia": [16.67, 16.67, 16.67]},
        "start": {"joints": [-1.475, -0.67, -1.893, -2.15, -1.571, 3.045],
                  "base_attitude": [0.0, 0.0, 0.0]},
        "goal": {"capture_time": 10.0, "base_attitude": [-0.0262, 0.0, 0.0]},
        "target": {"position": [1.70, 0.25, -0.10], "attitude": [0.0, 0.0, ROLL0],
                   "angular_velocity": [math.radians(3.0), 0.0, 0.0],
                   "grasp_position": [-0.40, -0.15, 0.0],
                   "grasp_attitude": [0.0, math.pi / 2, 0.0]},
        "obstacles": [{"name": "target_body", "on": "target", "center": [0.0, 0.0, 0.0],
                       "size": [0.6, 0.6, 0.6]}],
        "planner": {"algorithm": "optimize", "g_rrt": -2.0},
        "limits": {"torque": [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]},
    }


def _parse(data: dict[str, Any]) -> Any:
    return parse_scenario(data, Path("/tmp/capture.toml"))


def _refused(data: dict[str, Any], message: str) -> None:
    with pytest.raises(ScenarioError) as err:
        _parse(data)
    assert str(err.value) == f"/tmp/capture.toml: {message}"


def test_a_planar_target_spins_about_z_from_its_pose_at_t0():
    sc = _parse(planar())
    assert sc.capture_time_s == T_C and sc.target.mass_kg == 50.0
    motion = sc.target.motion()
    assert np.array_equal(motion.omega0, [0.0, 0.0, SPIN]) and motion.inertia is None
    capture = sc.target.capture(motion, T_C, sc.capture_tolerances)
    for t in (0.0, 7.0, T_C):
        yaw = YAW0 + SPIN * t
        expected = np.array([1.5, -0.1, 0.0]) + 0.3 * np.array([-math.cos(yaw),
                                                                -math.sin(yaw), 0.0])
        assert np.allclose(capture.grasp.pose(t)[0][0], expected, atol=1e-12)
    assert not capture.match_attitude  # no grasp_attitude: the position is matched
    assert np.allclose(capture.grasp.pose(T_C)[0][0], [1.2, -0.1, 0.0], atol=1e-12)
    assert [ob.on_target for ob in sc.obstacles] == [False, True]
    # the end effector's tolerance at the capture is the capture's position tolerance
    assert sc.tol_end_effector_m == sc.capture_tolerances.position_m == 0.001


def test_a_3d_target_tumbles_with_an_inertia_and_matches_a_grasp_attitude():
    data = ur5()
    data["target"]["inertia"] = [[10.0, 0.5, 0.0], [0.5, 12.0, 0.0], [0.0, 0.0, 15.0]]
    data["target"]["velocity"] = [0.001, 0.0, 0.0]
    data["tolerance"] = {"capture_velocity": 0.002}
    sc = _parse(data)
    motion = sc.target.motion()
    assert motion.inertia is not None and np.array_equal(motion.v, [0.001, 0.0, 0.0])
    capture = sc.target.capture(motion, 10.0, sc.capture_tolerances)
    assert capture.match_attitude
    assert sc.capture_tolerances.velocity_m_s == 0.002
    assert sc.capture_tolerances.angular_velocity_deg_s == 0.05  # the default
    # three moments are the diagonal tensor
    data["target"]["inertia"] = [10.0, 12.0, 15.0]
    assert np.array_equal(_parse(data).target.inertia_kgm2, np.diag([10.0, 12.0, 15.0]))


def _with(data: dict[str, Any], section: str, **values: Any) -> dict[str, Any]:
    out = copy.deepcopy(data)
    table = out.setdefault(section, {})
    for key, value in values.items():
        if value is None:
            table.pop(key, None)
        else:
            table[key] = value
    return out


def _without_target(data: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(data)
    del out["target"]
    out["goal"].pop("capture_time")
    out["goal"]["end_effector"] = [1.2, -0.1]
    out["obstacles"] = out["obstacles"][:1]
    return out


REFUSED = [
    (lambda: _with(ur5(), "target", angular_velocity=[0.1, 0.0]),
     "[target] angular_velocity: expected 3 values, got 2"),
    (lambda: _with(planar(), "target", angular_velocity=[0.0, 0.0, 0.1]),
     "[target] angular_velocity: expected 1 values, got 3"),
    (lambda: _with(planar(), "target", position=[1.5, -0.1, 0.0]),
     "[target] position: expected 2 values, got 3"),
    (lambda: _with(planar(), "target", grasp_position=None),
     "[target] grasp_position: missing (required)"),
    (lambda: _with(planar(), "target", spin=1.0),
     "[target] spin: unknown key; valid: angular_velocity, attitude, grasp_attitude, "
     "grasp_position, inertia, mass, position, velocity"),
    (lambda: _with(planar(), "target", inertia=[1.0, 1.0, 1.0]),
     "[target] inertia: a planar target's inertia is one number, its moment about z (kg·m²; "
     "it spins about z at its constant rate), got [1.0, 1.0, 1.0]"),
    (lambda: _with(planar(), "target", inertia=-2.0),
     "[target] inertia: must be positive definite (moments > 0), got -2.0"),
    (lambda: _with(ur5(), "target", inertia=[1.0, -1.0, 1.0]),
     "[target] inertia: must be positive definite (moments > 0), got [1.0, -1.0, 1.0]"),
    (lambda: _with(ur5(), "target", inertia=[[1.0, 0.5, 0.0], [0.0, 1.0, 0.0],
                                            [0.0, 0.0, 1.0]]),
     "[target] inertia: a 3×3 inertia must be symmetric"),
    (lambda: _with(ur5(), "target", inertia=[1.0, 1.0, 3.0]),
     "[target] inertia: principal moments [1.0, 1.0, 3.0] kg·m² break the triangle "
     "inequality I_3 ≤ I_1 + I_2 that every rigid body keeps"),
    (lambda: _with(planar(), "target", mass=-1.0), "[target] mass: must be > 0, got -1.0"),
    (lambda: _with(planar(), "goal", end_effector=[1.2, -0.1]),
     "[goal] end_effector: not with [target]: the target's grasp frame is the end "
     "effector's goal"),
    (lambda: _with(planar(), "goal", joints=[0.1, -1.5]),
     "[goal] joints: not with [target]: the target's grasp frame is the end effector's goal"),
    (lambda: _with(planar(), "goal", end_effector_attitude=[0.1]),
     "[goal] end_effector_attitude: not with [target]: the target's grasp frame is the end "
     "effector's goal"),
    (lambda: _with(planar(), "goal", capture_time=None),
     "[goal] capture_time: missing (required with [target]: the time of the capture, s, or "
     "[goal] capture_window)"),
    (lambda: _with(planar(), "goal", capture_time=0.0),
     "[goal] capture_time: must be > 0, got 0.0"),
    (lambda: _with(planar(), "goal", capture_time=601.0),
     "[goal] capture_time: must be ≤ 600 (s), got 601.0"),
    (lambda: _with(planar(), "target", angular_velocity=[60.0]),
     "[target] angular_velocity: the target turns 1200 rad by [goal] capture_time; at most "
     "1000 rad (larger angles lose the precision of sin and cos)"),
    (lambda: _with(_with(ur5(), "target", inertia=[1e-4, 1.0, 1.0],
                         angular_velocity=[0.0, 1.0, 0.0]), "goal", capture_time=600.0),
     "[target] inertia: the tumble to [goal] capture_time takes 6e+06 integration steps of "
     "0.0001 s (its smallest principal moment lets the body rate reach 100 rad/s); at most "
     "2000000"),
    (lambda: _with(planar(), "tolerance", capture_position=0.0),
     "[tolerance] capture_position: must be > 0, got 0.0"),
    (lambda: _with(planar(), "tolerance", end_effector=0.01),
     "[tolerance] end_effector: not with [target]: the end effector's tolerance at the "
     "capture is [tolerance] capture_position"),
    (lambda: _with(planar(), "trajectory", duration=30.0),
     "[trajectory] duration: not with [target]: the motion ends at [goal] capture_time"),
    (lambda: _with(planar(), "trajectory", timing="time-optimal"),
     "[trajectory] timing: a capture is timed to meet the target at [goal] capture_time; "
     "only timing = \"uniform\""),
    (lambda: _with(planar(), "planner", algorithm="birrt"),
     "[planner] algorithm: moving targets are planned by optimize (apf, birrt and rrt plan "
     "to a still goal)"),
    (lambda: _with(_without_target(planar()), "goal", capture_time=20.0),
     "[goal] capture_time: needs a [target] (the moving target to capture)"),
    (lambda: _with(_without_target(planar()), "tolerance", capture_velocity=0.01),
     "[tolerance] capture_velocity: needs a [target] (the moving target to capture)"),
    (lambda: {**_without_target(planar()), "obstacles": planar()["obstacles"]},
     "[obstacles #2] on: \"target\" needs a [target] section (the moving target the "
     "obstacle belongs to)"),
    (lambda: {**planar(), "obstacles": [{"center": [0.0, 0.0], "size": [0.1, 0.1],
                                         "on": "moon"}]},
     "[obstacles #1] on: expected one of 'inertial', 'target', got 'moon'"),
]


@pytest.mark.parametrize(("make", "message"), REFUSED,
                         ids=[re.sub(r"\W+", "_", m[:50]) for _, m in REFUSED])
def test_a_bad_capture_is_refused_naming_the_key(make: Any, message: str):
    _refused(make(), message)


def test_the_planner_overrides_meet_the_same_check():
    """``ffplan plan --planner birrt`` goes through ``with_overrides``: refused too."""
    sc = _parse(planar())
    with pytest.raises(ScenarioError, match=r"\[planner\] algorithm: moving targets are "
                                            r"planned by optimize"):
        sc.with_overrides(algorithm="rrt")


def test_the_cli_refuses_a_tree_planner_for_a_moving_target_before_planning(tmp_path: Path):
    path = tmp_path / "capture.toml"
    path.write_text(tomli_w.dumps(scenario_toml(_parse(planar()))), encoding="utf-8")
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "ffplan", "plan", str(path), "--planner",
                           "birrt", "-o", str(out)], capture_output=True, text=True,
                          timeout=120, check=False)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip() == (
        f"ffplan: error: {path}: [planner] algorithm: moving targets are planned by optimize "
        "(apf, birrt and rrt plan to a still goal)")
    assert not out.exists()


@pytest.mark.parametrize("make", [planar, ur5], ids=["planar", "ur5"])
def test_the_scenario_as_run_reads_back_the_same_capture(make: Any):
    data = make()
    if make is ur5:
        data["target"].update(inertia=[10.0, 12.0, 15.0], velocity=[0.001, 0.0, 0.0],
                              mass=80.0)
        data["tolerance"] = {"capture_angular_velocity": 0.1}
    sc = _parse(data)
    again = _parse(scenario_toml(sc))
    for name in ("position_m", "attitude", "angular_velocity_rad_s", "velocity_m_s",
                 "grasp_position_m", "grasp_attitude", "inertia_kgm2"):
        a, b = getattr(sc.target, name), getattr(again.target, name)
        assert (a is None and b is None) or np.array_equal(a, b), name
    assert again.target.mass_kg == sc.target.mass_kg
    assert again.capture_time_s == sc.capture_time_s
    assert again.capture_tolerances == sc.capture_tolerances
    assert again.tol_end_effector_m == sc.tol_end_effector_m
    assert [ob.on_target for ob in again.obstacles] == [ob.on_target for ob in sc.obstacles]
    assert np.array_equal(again.obstacles[-1].center, sc.obstacles[-1].center)


def test_a_planar_capture_task_ends_at_the_grasp_frame_at_t_c():
    problem = load_problem(_parse(planar()))
    capture = problem.capture
    assert capture is not None and capture.t_c == T_C and capture.mass_kg == 50.0
    goal = problem.end_effector_goal
    assert goal is not None and goal.moving and goal.rotation is None
    grasp_tc = capture.grasp.pose(T_C)[0][0]
    assert np.array_equal(goal.position, grasp_tc)
    assert np.array_equal(goal.pose_at(T_C)[0], grasp_tc)
    # the goal joints put the end effector on the grasp point at the goal attitude
    assert np.linalg.norm(problem.goal_ee - grasp_tc) < 1e-6
    assert problem.tolerances.end_effector_m == capture.tolerances.position_m


def test_the_goal_is_checked_against_the_target_where_it_is_at_t_c():
    """An obstacle on the grasp point at t_c (elsewhere at t = 0) blocks every goal branch."""
    data = planar()
    data["obstacles"][1].update(center=[-0.3, 0.0], size=[0.05, 0.05])
    with pytest.raises(UnreachableGoalError, match=r"capture\.toml: \[target\] "
                       r"grasp_position: the grasp frame at \[goal\] capture_time: .*collides"):
        load_problem(_parse(data))


def test_the_start_is_checked_against_the_target_where_it_is_at_t0():
    """An obstacle on the target over the start's end effector at t = 0 (elsewhere at t_c)."""
    data = planar()
    yaw = -YAW0  # body coordinates of (0.7, -0.1) m at t = 0
    offset = np.array([0.7 - 1.5, 0.0])
    body = [offset[0] * math.cos(yaw), offset[0] * math.sin(yaw)]
    data["obstacles"][1].update(center=body, size=[0.05, 0.05])
    with pytest.raises(InfeasibleStartError, match=r"\[start\] joints: the configuration "
                                                   r"collides \(.*target_body"):
        load_problem(_parse(data))


def test_a_ur5_capture_task_meets_the_grasp_pose_at_t_c():
    problem = load_problem(_parse(ur5()))
    capture = problem.capture
    assert capture is not None and capture.match_attitude
    p, R = capture.grasp.pose(10.0)
    goal = problem.end_effector_goal
    assert goal is not None and np.array_equal(goal.position, p[0])
    assert np.array_equal(goal.rotation, R[0])
    # level at t_c: the grasp frame is ur5_capture's goal pose (tool z along +x)
    assert np.allclose(p[0], [1.30, 0.10, -0.10], atol=1e-12)
    assert np.allclose(R[0][:, 2], [1.0, 0.0, 0.0], atol=1e-12)
    kind = problem.chaser.kind
    ee, ee_R, _ = end_effector_pose(problem.chaser, problem.goal_joints,
                                    kind.matrix(kind.element(problem.goal_att)), problem.r_cm)
    assert np.linalg.norm(ee - p[0]) < 1e-6
    assert np.allclose(ee_R, R[0], atol=1e-6)


def test_a_grasp_point_the_start_already_meets_is_refused():
    """The grasp point at t_c on the start's end effector (0.7, −0.1) m: no motion to plan."""
    data = planar()
    data["goal"]["base_attitude"] = [0.0]
    data["target"]["position"] = [1.0, -0.1]
    data["obstacles"] = data["obstacles"][:1]
    with pytest.raises(ScenarioError, match=r"\[target\] grasp_position: the start already "
                                            r"meets the goal"):
        load_problem(_parse(data))


def test_a_scenario_built_through_the_api_keeps_target_and_capture_time_together():
    sc = _parse(planar())
    with pytest.raises(ScenarioError, match=r"\[goal\] capture_time: a \[target\] needs its "
                                            r"capture time"):
        dataclasses.replace(sc, capture_time_s=None)
    with pytest.raises(ScenarioError, match=r"\[goal\] capture_time: must be ≤ 600"):
        dataclasses.replace(sc, capture_time_s=1e9)


def test_a_target_without_a_planner_named_is_planned_by_the_one_that_plans_moving_goals():
    data = planar()
    data.get("planner", {}).pop("algorithm", None)
    assert _parse(data).planner.algorithm == "optimize"
    # without a target the default stays the paper's planner
    still = _without_target(planar())
    still["planner"].pop("algorithm")
    assert _parse(still).planner.algorithm == "birrt"
