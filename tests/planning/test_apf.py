"""The potential-field baseline: the field on a toy point robot, the chaser's workspace
quantities against finite differences, momentum conservation, and the paper scenario."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from ffplan.planning.apf import APFOptions, field_torques, plan_apf

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"


@dataclass
class _WS:
    ee_position: np.ndarray
    ee_jacobian: np.ndarray
    distances: np.ndarray
    distance_gradients: np.ndarray


class PointRobot:
    """A unit point mass in the plane (θ = position) and one disc obstacle."""

    n_joints = 2

    def __init__(self, center=(0.5, 0.0), radius=0.1) -> None:
        self.center = np.asarray(center, dtype=float)
        self.radius = radius
        self.lower = np.array([-2.0, -2.0])
        self.upper = np.array([2.0, 2.0])

    def theta(self, s):
        return s[:2]

    def joint_rates(self, s):
        return s[2:]

    def evaluate(self, s, influence_m=np.inf):
        d = s[:2] - self.center
        r = float(np.linalg.norm(d))
        return _WS(s[:2].copy(), np.eye(2), np.array([r - self.radius]), (d / r)[None, :])

    def step(self, s, tau, damping, dt):
        def f(x):
            return np.concatenate([x[2:], tau - damping * x[2:]])

        k1 = f(s)
        k2 = f(s + 0.5 * dt * k1)
        k3 = f(s + 0.5 * dt * k2)
        k4 = f(s + dt * k3)
        return s + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_free_descent_reaches_the_target_at_rest():
    robot = PointRobot(center=(5.0, 5.0))
    res = plan_apf(robot, np.zeros(4), np.array([0.6, -0.3]), APFOptions(damping_nms=9.0))
    assert res.success and res.failure is None
    assert res.escapes == 0
    assert np.linalg.norm(res.states[-1, :2] - [0.6, -0.3]) < 1e-3
    assert np.linalg.norm(res.states[-1, 2:]) < 1e-3
    assert res.torques.shape == (res.states.shape[0] - 1, 2)


def test_obstacle_on_the_line_is_a_local_minimum_escaped_without_contact():
    # the disc sits exactly on the straight line: the pure descent stalls in front of it
    robot = PointRobot(center=(0.5, 0.0), radius=0.1)
    opts = APFOptions(damping_nms=9.0, eta=1e-2, rho0_m=0.2, seed=3)
    res = plan_apf(robot, np.zeros(4), np.array([1.0, 0.0]), opts)
    assert res.escapes >= 1
    assert res.success
    assert res.min_distance_m > 0.0
    gaps = np.linalg.norm(res.states[:, :2] - robot.center, axis=1) - robot.radius
    assert gaps.min() > 0.0
    # the kept motion is one continuous simulation: every sample follows from the previous
    for k in (0, len(res.torques) // 2, len(res.torques) - 1):
        nxt = robot.step(res.states[k], res.torques[k], opts.damping_nms, opts.dt_s)
        assert np.allclose(nxt, res.states[k + 1])
    again = plan_apf(robot, np.zeros(4), np.array([1.0, 0.0]), opts)
    assert np.array_equal(again.states, res.states)


def test_repulsion_is_minus_the_gradient_of_the_potential():
    robot = PointRobot(center=(0.5, 0.0), radius=0.1)
    o = APFOptions()
    x = np.array([0.37, 0.02, 0.0, 0.0])
    target = np.array([1.0, 0.0])

    def potential(s):
        ws = robot.evaluate(s)
        u = 0.5 * o.k_att * np.sum((ws.ee_position - target) ** 2)
        rho = ws.distances[0]
        if rho < o.rho0_m:
            u += 0.5 * o.eta * (1.0 / rho - 1.0 / o.rho0_m) ** 2
        return u

    tau_att, tau_rep, _, _ = field_torques(robot, x, target, o)
    h = 1e-7
    grad = np.array([(potential(x + h * e) - potential(x - h * e)) / (2 * h)
                     for e in np.eye(4)[:2]])
    assert np.allclose(tau_att + tau_rep, -grad, rtol=1e-5, atol=1e-6)


# -- the chaser ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def paper_problem():
    from ffplan.scenario import load_scenario
    from ffplan.scenario.problem import load_problem

    return load_problem(load_scenario(PAPER), n_threads=1)


@pytest.fixture(scope="module")
def ur5_problem(tmp_path_factory):
    from ffplan.scenario import parse_scenario
    from ffplan.scenario.problem import load_problem

    data = {
        "robot": {"model": "ur5_chaser"},
        "start": {"joints": [0.0, -1.2, 1.4, -0.6, 0.4, 0.2], "base_attitude": [0.0, 0.0, 0.0]},
        "goal": {"joints": [0.4, -1.0, 1.2, -0.5, 0.3, 0.1], "base_attitude": [0.1, 0.0, 0.0]},
        "obstacles": [{"shape": "sphere", "center": [1.0, 0.6, 0.4], "radius": 0.1}],
        "planner": {"g_rrt": -2.0},  # RK4-stable damping for the UR5's light wrist
    }
    return load_problem(parse_scenario(data, tmp_path_factory.mktemp("ur5") / "s.toml"),
                        n_threads=1)


@pytest.mark.parametrize("name", ["paper_problem", "ur5_problem"])
def test_generalized_jacobian_matches_the_zero_momentum_replay(name, request):
    """J*·Δθ equals the end-effector displacement of the momentum-conserving replay."""
    from ffplan.dynamics.workspace import ChaserWorkspace
    from ffplan.simulation.replay import replay_joint_path

    pr = request.getfixturevalue(name)
    ws = ChaserWorkspace(pr.system)
    q0 = ws.evaluate(pr.start_state)
    rng = np.random.default_rng(0)
    d = 1e-6 * rng.standard_normal(pr.chaser.n_joints)
    att0 = pr.start_att[0] if pr.chaser.base == "planar" else pr.start_att
    rep = replay_joint_path(pr.chaser, np.stack([pr.start_joints, pr.start_joints + d]), att0,
                            pr.r_cm)
    dim = q0.ee_position.size
    assert np.allclose(rep.ee_position[0, :dim], q0.ee_position, atol=1e-12)
    moved = rep.ee_position[1, :dim] - rep.ee_position[0, :dim]
    assert np.allclose(moved, q0.ee_jacobian @ d, rtol=1e-4, atol=1e-12)


def test_distance_gradients_match_finite_differences(paper_problem):
    from ffplan.dynamics.workspace import ChaserWorkspace
    from ffplan.simulation.replay import replay_joint_path

    pr = paper_problem
    ws = ChaserWorkspace(pr.system)
    theta = np.array([1.049, -2.443])  # link 2 a few cm from the obstacle
    # a turned satellite: with ψ = 0 its face is parallel to the obstacle's (a kink of ρ)
    psi0 = 0.1
    x = pr.system.pack(theta, np.zeros(pr.chaser.model.nv), np.array([psi0]))
    q0 = ws.evaluate(x)
    nv = pr.chaser.model.nv

    def distances(th):
        rep = replay_joint_path(pr.chaser, np.stack([theta, th]), psi0, pr.r_cm)
        return ws.evaluate(pr.system.pack(th, np.zeros(nv), np.array([rep.att[1]]))).distances

    # central differences; coal's GJK is accurate to ~1e-9 m here, so h = 1e-5 rad
    h = 1e-5
    for i in range(pr.chaser.n_joints):
        d = np.zeros(pr.chaser.n_joints)
        d[i] = h
        fd = (distances(theta + d) - distances(theta - d)) / (2 * h)
        assert np.allclose(fd, q0.distance_gradients[:, i], rtol=1e-4, atol=1e-5)


def test_dynamics_step_keeps_zero_momentum(paper_problem):
    from ffplan.dynamics.state import momentum_world
    from ffplan.dynamics.workspace import ChaserWorkspace

    pr = paper_problem
    ws = ChaserWorkspace(pr.system)
    x = pr.start_state
    for _ in range(50):
        x = ws.step(x, np.array([1.5, -0.8]), 2.0, 0.01)
    assert np.linalg.norm(ws.joint_rates(x)) > 0.05
    q = pr.system.configurations(x[None, :])[0]
    assert np.abs(momentum_world(pr.chaser, q, pr.system.velocity(x))).max() < 1e-6


@pytest.mark.slow
def test_apf_on_the_paper_scenario_writes_a_valid_run(tmp_path):
    from ffplan.run.plan import plan
    from ffplan.run.rundir import read_run, write_run
    from ffplan.scenario import load_scenario

    outcome = plan(load_scenario(PAPER).with_overrides(algorithm="apf"), n_threads=1)
    out = write_run(outcome, tmp_path / "apf")
    summary, header, rows = read_run(out)
    assert json.loads((out / "summary.json").read_text())["d_ab"] is None
    assert summary.planner == "apf" and summary.n_ab == 0
    assert summary.collision_free and summary.within_joint_limits
    # the field brings the end effector to the target but ignores the attitude (Table III)
    assert summary.final_end_effector_error_m < 0.01
    assert summary.final_base_attitude_error_deg > 1.0
    assert not summary.success and "attitude" in summary.reason
    assert header[:3] == ["t", "theta_1", "theta_2"]
    assert np.allclose(rows[0, 1:3], [0.982, -2.608])
    trees = np.load(out / "trees.npz")
    assert trees["a_states"].shape[0] == summary.tree_sizes[0]
    # the written torques are the field's own (the path is an integrated trajectory, not
    # re-smoothed): no spike at t = 0 beyond what the field commanded
    tau = rows[:, [header.index("tau_1"), header.index("tau_2")]]
    field = trees["a_controls"][1:]
    assert np.all(np.abs(tau).max(axis=0) <= 1.05 * np.abs(field).max(axis=0))
    assert np.allclose(tau[0], field[0], rtol=0.05)
