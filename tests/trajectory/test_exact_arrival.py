"""Exact arrival: the corrected path's replay ends at the goal, clear of obstacles and limits."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from ffplan._types import BoolArray, FloatArray
from ffplan.bases.rotations import zyx_to_quat
from ffplan.collision import CollisionOptions, CollisionScene
from ffplan.collision.obstacles import Obstacle
from ffplan.dynamics.system import FreeFloatingSystem, SystemOptions
from ffplan.errors import ScenarioError
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.ik import end_effector_pose
from ffplan.run.plan import finish, plan
from ffplan.run.rundir import write_run
from ffplan.run.verify import verify_run
from ffplan.scenario import load_scenario, parse_scenario
from ffplan.scenario.problem import Problem, load_problem
from ffplan.simulation.replay import ReplayResult, replay_joint_path
from ffplan.task import BaseAttitudeGoal, JointGoal, Margins, Task, Tolerances
from ffplan.trajectory import moving_average
from ffplan.trajectory.exact_arrival import (
    ArrivalOptions,
    bumps,
    exact_arrival,
    smoothstep5,
)
from ffplan.trajectory.timing import sample_times

MODELS = Path(__file__).resolve().parents[2] / "models"
DT = 0.01  # s, path spacing of the trees
SAMPLE_DT = 0.0025


@pytest.fixture(scope="module")
def paper() -> Problem:
    return load_problem(load_scenario(MODELS / "scenarios/paper_planar.toml"), n_threads=1)


def _detour(a: FloatArray, b: FloatArray, detour: FloatArray, duration: float
            ) -> tuple[FloatArray, FloatArray]:
    """A path a → b at rest at both ends, bent by ``detour`` (rad) in the middle."""
    t = np.arange(0.0, duration + 0.5 * DT, DT)
    u = t / t[-1]
    theta = a + np.outer(smoothstep5(u), b - a) + np.outer(np.sin(np.pi * u) ** 2, detour)
    return t, theta


def _with_gap(t: FloatArray, theta: FloatArray, shift: FloatArray, u_connect: float
              ) -> FloatArray:
    """The path after ``u_connect`` shifted by ``shift``, as the joint shift of T_B leaves it."""
    u = t / t[-1]
    step = smoothstep5((u - u_connect) / 0.02)
    return moving_average(theta + np.outer(step, shift), 25)


def _replay(chaser: ChaserModel, t: FloatArray, theta: FloatArray, att0: FloatArray,
            r_cm: FloatArray) -> tuple[FloatArray, FloatArray, ReplayResult]:
    """The samples time_parametrize writes (θ, θ̇ in the tree's timing) and their replay."""
    spline = CubicSpline(t, theta, axis=0, bc_type="clamped")
    s = sample_times(t, SAMPLE_DT)
    g0 = chaser.kind.element(att0)
    return spline(s), spline(s, 1), replay_joint_path(chaser, spline(s), g0, r_cm)


def _target(chaser: ChaserModel, scene: CollisionScene, t: FloatArray, theta: FloatArray,
            start_att: FloatArray, r_cm: FloatArray) -> Task:
    """The task whose goal the gap-free path reaches (a goal a planner could connect to)."""
    rep = _replay(chaser, t, theta, start_att, r_cm)[2]
    att = rep.att[-1]
    goal_att = chaser.kind.coords(att)
    R = chaser.kind.matrix(att)
    ee = end_effector_pose(chaser, theta[-1], R, r_cm)[0]
    system = FreeFloatingSystem(chaser, scene, r_cm, SystemOptions(), start_att)
    return Task(chaser, scene, system, theta[0].copy(), start_att, r_cm,
                JointGoal(theta[-1].copy()), BaseAttitudeGoal(goal_att), theta[-1].copy(), ee,
                Tolerances(1e-3, 1e-3), Margins())


def _check(chaser: ChaserModel, scene: CollisionScene, t: FloatArray, gapped: FloatArray,
           target: Task, t_connect: float, att_tol_deg: float, ee_tol_m: float) -> None:
    result = exact_arrival(dataclasses.replace(target, chaser=chaser, scene=scene), t, gapped,
                           sample_dt=SAMPLE_DT, t_connect=t_connect)
    assert result.converged, result.reason
    theta, dtheta, rep = _replay(chaser, t, result.theta_path, target.start_att, target.r_cm)
    dim = chaser.kind.workspace_dim
    ee_err = np.linalg.norm(rep.ee_position[-1, :dim] - target.goal_ee[:dim])
    att_err = chaser.kind.error_deg(rep.att[-1], chaser.kind.element(target.goal_att))
    assert att_err < att_tol_deg and ee_err < ee_tol_m
    assert result.base_attitude_error_deg == pytest.approx(att_err, abs=1e-9)
    np.testing.assert_allclose(theta[-1], target.goal_joints, atol=1e-12)
    np.testing.assert_allclose(theta[0], gapped[0], atol=1e-12)
    np.testing.assert_allclose(dtheta[[0, -1]], 0.0, atol=1e-12)  # at rest at both ends
    assert np.all(theta >= chaser.lower_limits) and np.all(theta <= chaser.upper_limits)
    # the correction introduces no collision (a large random gap can make the uncorrected
    # path itself touch the block; those samples are not the correction's doing)
    uncorrected = _replay(chaser, t, gapped, target.start_att, target.r_cm)[2]
    assert not (scene.collides(rep.q) & ~scene.collides(uncorrected.q)).any()


def test_bumps_vanish_with_their_slopes_at_the_ends() -> None:
    u = np.linspace(0.0, 1.0, 2001)
    for count in (1, 4, 9):
        phi, dphi = bumps(u, count)
        assert np.all(phi[[0, -1]] == 0.0) and np.all(dphi[[0, -1]] == 0.0)
        np.testing.assert_allclose(np.gradient(phi, u, axis=0), dphi, atol=2e-3 * count**2)
        assert np.allclose(phi.max(axis=0), 1.0, atol=1e-3)


@pytest.fixture(scope="module")
def planar_case(paper: Problem) -> tuple[FloatArray, FloatArray, Task]:
    """A collision-free detour around the paper's obstacle and the target it reaches."""
    t, theta = _detour(paper.start_joints, paper.goal_joints, np.array([1.5, -0.25]), 10.0)
    return t, theta, _target(paper.chaser, paper.scene, t, theta, paper.start_att, paper.r_cm)


@settings(max_examples=6, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05)), st.floats(0.3, 0.7))
def test_planar_gap_is_closed_without_collisions(
    paper: Problem, planar_case: tuple[FloatArray, FloatArray, Task],
    shift: tuple[float, float], u_connect: float,
) -> None:
    t, theta, target = planar_case
    gapped = _with_gap(t, theta, np.array(shift), u_connect)
    _check(paper.chaser, paper.scene, t, gapped, target, u_connect * t[-1], 1e-6, 1e-7)


@pytest.fixture(scope="module")
def ur5_case(ur5: ChaserModel) -> tuple[CollisionScene, FloatArray, FloatArray, Task]:
    """UR5 chaser, a detour, the target it reaches and a block 19 mm from the detour."""
    block = Obstacle(shape="box", center=np.array([0.67, 0.376, -0.141]),
                     rotation_zyx=np.zeros(3), size=np.array([0.1, 0.1, 0.1]),
                     name="block")
    scene = CollisionScene(ur5, [block], CollisionOptions(margin_m=0.005))
    a = np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0])
    b = np.array([0.8, -1.1, 1.2, -1.0, -1.2, 0.6])
    t, theta = _detour(a, b, np.array([0.3, -0.4, 0.5, 0.6, 0.4, -0.5]), 6.0)
    start = zyx_to_quat(np.array([0.1, -0.05, 0.02]))
    target = _target(ur5, scene, t, theta, start, np.array([0.05, 0.0, -0.02]))
    return scene, t, theta, target


@settings(max_examples=4, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.floats(-0.05, 0.05), min_size=6, max_size=6), st.floats(0.3, 0.7))
def test_3d_gap_is_closed_on_so3(
    ur5: ChaserModel, ur5_case: tuple[CollisionScene, FloatArray, FloatArray, Task],
    shift: list[float], u_connect: float,
) -> None:
    scene, t, theta, target = ur5_case
    gapped = _with_gap(t, theta, np.array(shift), u_connect)
    _check(ur5, scene, t, gapped, target, u_connect * t[-1], 1e-6, 1e-7)


class _JointWall:
    """A stand-in scene: a configuration 'collides' when joint 2 goes below ``floor``."""

    def __init__(self, nq_base: int, floor: float) -> None:
        self.nq_base, self.floor = nq_base, floor
        self.options = CollisionOptions()
        self.has_margins = True  # collides(with_margin=True) is asked

    def collides(self, q: FloatArray, with_margin: bool = False) -> BoolArray:
        return np.atleast_2d(q)[:, self.nq_base + 1] < self.floor

    def min_distance(self, q: FloatArray) -> float:
        return float(np.asarray(q)[self.nq_base + 1] - self.floor)


def test_bumps_that_would_collide_or_pass_a_limit_are_dropped(
    paper: Problem, planar_case: tuple[FloatArray, FloatArray, Task]
) -> None:
    t, theta, target = planar_case
    gapped = _with_gap(t, theta, np.array([0.05, -0.05]), 0.5)
    free = exact_arrival(dataclasses.replace(target, scene=None), t, gapped,  # type: ignore[arg-type]
                         sample_dt=SAMPLE_DT, t_connect=5.0)
    assert free.converged and free.rounds == 1
    # a wall and a joint limit between the uncorrected path and the unconstrained correction
    floor = 0.5 * (gapped[:, 1].min() + free.theta_path[:, 1].min())
    top = 0.5 * (gapped[:, 0].max() + free.theta_path[:, 0].max())
    assert free.theta_path[:, 1].min() < floor < gapped[:, 1].min()
    model = pin.Model(paper.chaser.model)
    model.upperPositionLimit[paper.chaser.nq_base] = top
    narrow = dataclasses.replace(paper.chaser, model=model)
    wall = _JointWall(paper.chaser.nq_base, floor)
    walled = dataclasses.replace(target, chaser=narrow, scene=wall)  # type: ignore[arg-type]
    result = exact_arrival(walled, t, gapped, sample_dt=SAMPLE_DT, t_connect=5.0)
    assert result.converged, result.reason
    assert result.rounds > 1 and result.base_attitude_error_deg < 1e-6
    theta_s, _, rep = _replay(narrow, t, result.theta_path, target.start_att, target.r_cm)
    assert theta_s[:, 0].max() <= top and theta_s[:, 1].min() >= floor
    assert np.rad2deg(abs(rep.att[-1] - target.goal_att[0])) < 1e-6


def test_the_step_is_weighted_away_from_a_close_obstacle(
    paper: Problem, planar_case: tuple[FloatArray, FloatArray, Task]
) -> None:
    t, theta, target = planar_case
    gapped = _with_gap(t, theta, np.array([0.05, -0.05]), 0.5)
    # a wall 1 cm below joint 2's lowest point: never hit, but close where joint 2 is lowest
    wall = _JointWall(paper.chaser.nq_base, gapped[:, 1].min() - 0.01)
    where = np.argmin(gapped[:, 1])
    moved = {}
    for d0 in (0.0, 0.05):
        walled = dataclasses.replace(target, scene=wall)  # type: ignore[arg-type]
        r = exact_arrival(walled, t, gapped, sample_dt=SAMPLE_DT, t_connect=5.0,
                          options=ArrivalOptions(clearance_weight_m=d0, weighted_first=True))
        assert r.converged and r.base_attitude_error_deg < 1e-6
        moved[d0] = abs(r.theta_path[where, 1] - gapped[where, 1])
    assert moved[0.05] < 0.1 * moved[0.0]


def test_an_unreachable_attitude_keeps_the_uncorrected_path(
    paper: Problem, planar_case: tuple[FloatArray, FloatArray, Task]
) -> None:
    t, theta, target = planar_case
    far = dataclasses.replace(target, base_goal=BaseAttitudeGoal(target.goal_att
                                                                 + np.deg2rad(60.0)))
    result = exact_arrival(far, t, theta, sample_dt=SAMPLE_DT, t_connect=5.0)
    assert not result.converged and "did not converge" in result.reason
    assert result.theta_path is theta or np.array_equal(result.theta_path, theta)
    assert result.uncorrected_base_attitude_error_deg == pytest.approx(60.0, abs=1e-6)


def test_exact_arrival_is_on_by_default_and_can_be_switched_off() -> None:
    data = tomllib.loads((MODELS / "scenarios/paper_planar.toml").read_text())
    assert parse_scenario(data).planner.exact_arrival
    data["planner"]["exact_arrival"] = False
    assert not parse_scenario(data).planner.exact_arrival
    data["planner"]["exact_arrival"] = "no"
    with pytest.raises(ScenarioError, match=r"\[planner\] exact_arrival"):
        parse_scenario(data)


@pytest.mark.slow
def test_paper_plan_at_5000_vertices_arrives_exactly(tmp_path: Path) -> None:
    scenario = load_scenario(MODELS / "scenarios/paper_planar.toml").with_overrides(
        n_vertices=5000, seed=1)
    out = plan(scenario)
    s = out.summary
    assert s.exact_arrival is not None and s.exact_arrival.converged and s.success, s.reason
    write_run(out, tmp_path / "run")
    report = verify_run(tmp_path / "run", forward=False).report  # replays trajectory.csv
    assert report["replay_base_attitude_error_deg"] <= 1e-4
    assert report["replay_end_effector_error_m"] <= 1e-5
    assert report["collision_free"] and report["within_joint_limits"]
    assert s.uncorrected_base_attitude_error_deg > 100 * s.final_base_attitude_error_deg
    # switched off, the same trees give the paper's uncorrected plan
    off_problem = dataclasses.replace(
        out.problem, scenario=scenario.with_overrides(exact_arrival=False))
    off = finish(off_problem, out.planned, 0.0).summary
    assert off.exact_arrival is None and off.to_json()["exact_arrival"] == {"enabled": False}
    assert off.final_base_attitude_error_deg == pytest.approx(
        s.uncorrected_base_attitude_error_deg, rel=1e-9)
    assert off.final_end_effector_error_m == pytest.approx(
        s.uncorrected_end_effector_error_m, rel=1e-9)


@pytest.mark.slow
def test_a_path_that_grazes_the_obstacle_early_arrives_exactly(tmp_path: Path) -> None:
    """Table V's lighter base, seed 13, 5,000 vertices: the path runs 6–9 mm from the obstacle
    over its first third, and every correction spread over the whole path turns the arm into
    it; correcting only after the last near pass arrives."""
    raw = tomllib.loads((MODELS / "scenarios/paper_planar.toml").read_text())
    raw["robot"]["base_mass_scale"] = 0.5
    raw["planner"].update(n_vertices=5000, seed=13)
    out = plan(parse_scenario(raw, MODELS / "scenarios/paper_planar.toml"))
    s = out.summary
    ea = s.exact_arrival
    assert ea is not None and ea.converged and s.success, s.reason
    # the case this test is about (if a planner change grows other trees, find another seed)
    assert ea.frozen_until_s is not None and ea.frozen_until_s > 0.0
    write_run(out, tmp_path / "run")
    report = verify_run(tmp_path / "run", forward=False).report
    assert report["replay_base_attitude_error_deg"] <= 1e-4
    assert report["replay_end_effector_error_m"] <= 1e-5
    assert report["collision_free"] and report["within_joint_limits"]
