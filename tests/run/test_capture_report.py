"""summary.json's ``capture`` block and verify's simulated capture (issue 25).

The matched velocity at t_c is checked against Pinocchio's frame velocity of the replayed
state (the zero-momentum base velocity), and shown to fail when the planned path is re-timed
(the arrival rate or the start of the motion changed); the momentum a grasp takes on against
the target as point masses and the chaser's links placed by Pinocchio; ``verify``'s
simulation against the scenario's tolerances, and what a re-timed or mis-torqued run gives.
"""

from __future__ import annotations

import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import brentq

from ffplan.dynamics.inverse import joint_torques
from ffplan.dynamics.state import momentum_world, zero_momentum_base_velocity
from ffplan.optimize.capture import SIGMA, CaptureTiming
from ffplan.optimize.path import SplinePath
from ffplan.optimize.steer import SteerResult
from ffplan.run.capture import (
    CaptureMissed,
    capture_failures,
    capture_met,
    capture_report,
    simulated_capture,
)
from ffplan.run.plan import PlanOutcome, plan
from ffplan.run.rundir import write_run
from ffplan.run.summarize import summarize
from ffplan.run.verify import verify_run
from ffplan.scenario import load_scenario
from ffplan.simulation.forward import TorqueReference, simulate_torques
from ffplan.simulation.replay import ReplayResult, replay_joint_path
from ffplan.target import TargetMotion
from ffplan.trajectory import TimedTrajectory

CAPTURE = Path(__file__).resolve().parents[2] / "models" / "scenarios" / "capture"


@pytest.fixture(scope="module")
def spin5() -> PlanOutcome:
    """planar_spin_5 (a position capture; the chaser waits before it moves), planned once."""
    return plan(load_scenario(CAPTURE / "planar_spin_5.toml"), n_threads=1)


@pytest.fixture(scope="module")
def panda() -> PlanOutcome:
    """panda_spin_3 (3D, attitude and angular velocity matched too), planned once."""
    return plan(load_scenario(CAPTURE / "panda_spin_3.toml"), n_threads=1)


@pytest.fixture
def planned(request: pytest.FixtureRequest) -> PlanOutcome:
    return request.getfixturevalue(request.param)


class Retimer:
    """A planned capture's path θ(u), refitted from its rows, under any capture timing."""

    def __init__(self, out: PlanOutcome) -> None:
        steered = out.solution.record(SteerResult)
        assert steered is not None and steered.success and steered.timed is not None
        p = self.problem = out.problem
        self.path = SplinePath(p.start_joints, steered.goal_joints,
                               int(steered.report["n_free"]), free_end=True)
        self.X = self.path.fit(steered.u, steered.theta)
        assert np.abs(self.path.sample(steered.u).theta(self.X) - steered.theta).max() < 1e-7
        self.t = out.trajectory.t
        self.timing = self._timing(steered.u)

    def _timing(self, u: np.ndarray) -> CaptureTiming:
        """The plan's timing (σ = SIGMA), its start found from the rows' u(t)."""
        T = float(self.t[-1])
        k = int(np.argmin(np.abs(u - 0.5)))
        start = brentq(lambda s: float(CaptureTiming(T, s).u(self.t[k]) - u[k]), 0.0,
                       T * (1 - 1e-9), xtol=1e-14)
        timing = CaptureTiming(T, start, SIGMA)
        assert np.allclose(timing.u(self.t), u, rtol=0.0, atol=1e-10)
        return timing

    def trajectory(self, timing: CaptureTiming) -> tuple[TimedTrajectory, ReplayResult]:
        """The rows at the plan's times under ``timing``, their torques and replay."""
        u = timing.u(self.t)
        smp = self.path.sample(u)
        d1, d2 = smp.dtheta(self.X), self.path.second_derivative(u, self.X)
        rate, acc = timing.rate(self.t), timing.acceleration(self.t)
        theta = smp.theta(self.X)
        dtheta = d1 * rate[:, None]
        ddtheta = d2 * (rate**2)[:, None] + d1 * acc[:, None]
        chaser = self.problem.chaser
        traj = TimedTrajectory(self.t, theta, dtheta, ddtheta,
                               joint_torques(chaser, theta, dtheta, ddtheta), timing="capture")
        rep = replay_joint_path(chaser, theta, chaser.kind.element(self.problem.start_att),
                                self.problem.r_cm)
        return traj, rep

    def end_rate_factor(self, timing: CaptureTiming) -> float:
        """θ̇(t_c) under ``timing`` over the plan's (the path is the same)."""
        return float(timing.rate(timing.T) / self.timing.rate(self.timing.T))


def _end_state(problem, traj: TimedTrajectory, rep: ReplayResult
               ) -> tuple[np.ndarray, np.ndarray]:
    """(q, v) at t_c: the replayed configuration, the zero-momentum base velocity."""
    theta, dtheta = traj.theta[-1], traj.dtheta[-1]
    v = np.concatenate([zero_momentum_base_velocity(problem.chaser, theta, dtheta), dtheta])
    return rep.q[-1], v


def _relative_twist(problem, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's end-effector twist (CS_ine axes) minus the grasp frame's at t_c."""
    model, data = problem.chaser.model, problem.chaser.model.createData()
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    tw = pin.getFrameVelocity(model, data, problem.chaser.ee_frame_id, pin.LOCAL_WORLD_ALIGNED)
    (v_g,), (w_g,) = problem.capture.grasp.twist(np.array([problem.capture.t_c]))
    dim = problem.chaser.kind.workspace_dim
    rel_w = (np.asarray(tw.angular) - w_g)[problem.chaser.kind.rotation_axes]
    return (np.asarray(tw.linear) - v_g)[:dim], rel_w


@pytest.mark.parametrize("planned", ["spin5", "panda"], indirect=True)
def test_a_planned_capture_matches_the_grasp_frame_by_pinocchio(planned: PlanOutcome):
    """The plan's last row: Pinocchio's frame velocity equals the report's (J*'s) and both
    are within the tolerances; the chaser carries no momentum; no capture failure."""
    p, report = planned.problem, planned.summary.capture
    assert report is not None and planned.summary.success
    tol = p.capture.tolerances
    q, v = _end_state(p, planned.trajectory, planned.replay)
    assert np.abs(momentum_world(p.chaser, q, v)).max() < 1e-12
    rel_v, rel_w = _relative_twist(p, q, v)
    assert np.linalg.norm(rel_v) == pytest.approx(report.relative_velocity_m_s, abs=1e-12)
    assert np.rad2deg(np.linalg.norm(rel_w)) == pytest.approx(
        report.relative_angular_velocity_deg_s, abs=1e-9)
    assert report.relative_position_m <= tol.position_m
    assert report.relative_velocity_m_s <= tol.velocity_m_s
    if p.capture.match_attitude:
        assert report.relative_angular_velocity_deg_s <= tol.angular_velocity_deg_s
        assert report.relative_attitude_deg is not None and report.relative_attitude_deg < 1e-6
    assert capture_failures(p, report) == []
    # the grasp frame moves faster than the tolerance: arriving at rest would miss it
    assert np.linalg.norm(report.grasp_velocity) > tol.velocity_m_s


PERTURBED = [("spin5", "sigma", 1.1), ("spin5", "sigma", 0.9), ("spin5", "start", -1.0),
             ("panda", "sigma", 1.1)]


@pytest.mark.parametrize(("planned", "knob", "change"), PERTURBED, indirect=["planned"])
def test_a_perturbed_timing_misses_the_matched_velocity(planned: PlanOutcome, knob: str,
                                                        change: float):
    """The same path re-timed (σ scaled, or the motion started earlier): it still reaches the
    grasp at t_c, but θ̇(t_c) scales by f, so the relative twist is (f − 1)·twist_grasp; the
    report (and the summary) flag exactly the tolerances that misses."""
    p, retimer = planned.problem, Retimer(planned)
    base_traj, _ = retimer.trajectory(retimer.timing)
    assert np.allclose(base_traj.theta, planned.trajectory.theta, rtol=0.0, atol=1e-7)
    assert np.allclose(base_traj.dtheta, planned.trajectory.dtheta, rtol=0.0, atol=1e-6)
    timing = replace(retimer.timing, sigma=retimer.timing.sigma * change) if knob == "sigma" \
        else replace(retimer.timing, start=retimer.timing.start + change)
    f = retimer.end_rate_factor(timing)
    assert abs(f - 1.0) > 0.05
    traj, rep = retimer.trajectory(timing)
    q, v = _end_state(p, traj, rep)
    rel_v, rel_w = _relative_twist(p, q, v)
    (v_g,), (w_g,) = p.capture.grasp.twist(np.array([p.capture.t_c]))
    dim, axes = p.chaser.kind.workspace_dim, p.chaser.kind.rotation_axes
    expect_v = abs(f - 1.0) * float(np.linalg.norm(v_g[:dim]))
    expect_w = abs(f - 1.0) * float(np.rad2deg(np.linalg.norm(w_g[axes])))
    assert np.linalg.norm(rel_v) == pytest.approx(expect_v, rel=1e-4, abs=1e-6)
    report = capture_report(p, traj, rep)
    tol = p.capture.tolerances
    assert report.relative_position_m <= tol.position_m  # the path still arrives
    assert report.relative_velocity_m_s == pytest.approx(float(np.linalg.norm(rel_v)),
                                                         abs=1e-12)
    missed = {"velocity"} if expect_v > tol.velocity_m_s else set()
    if p.capture.match_attitude:
        assert np.rad2deg(np.linalg.norm(rel_w)) == pytest.approx(expect_w, rel=1e-4)
        if expect_w > tol.angular_velocity_deg_s:
            missed.add("angular velocity")
    assert missed  # the perturbation is large enough to miss something
    failures = capture_failures(p, report)
    assert all(isinstance(x, CaptureMissed) for x in failures)
    assert {x.what for x in failures} == missed
    summary = summarize(p, planned.solution, traj, rep, 0.0)
    assert not summary.success and "capture: relative" in summary.reason


def _point_masses(motion: TargetMotion, mass: float, t: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Six point masses with the target's mass, CoM and inertia: (m_i, x_i, ẋ_i) at t."""
    (p,), (R,) = motion.pose(t)
    (v,), (w,) = motion.twist(t)
    moments = np.linalg.eigvalsh(motion.inertia) if motion.inertia is not None \
        else np.zeros(3)
    axes = np.linalg.eigh(motion.inertia)[1] if motion.inertia is not None else np.eye(3)
    # six masses m/6 at ±d_k on principal axis k: I_k = (m/3)·(d_i² + d_j²)
    d2 = 1.5 / mass * (moments.sum() - 2.0 * moments)
    body = np.vstack([s * np.sqrt(max(d2[k], 0.0)) * axes[:, k] for k in range(3)
                      for s in (1.0, -1.0)])
    x = p + body @ R.T
    return np.full(6, mass / 6), x, v + np.cross(w, x - p)


def _chaser_links(problem, q: np.ndarray) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """(mass, CoM, rotational inertia about its CoM) of every chaser body, in CS_ine."""
    model, data = problem.chaser.model, problem.chaser.model.createData()
    pin.forwardKinematics(model, data, q)
    out = []
    for i in range(1, model.njoints):
        Y = data.oMi[i].act(model.inertias[i])
        out.append((float(Y.mass), np.asarray(Y.lever), np.asarray(Y.inertia)))
    return out


def _point_inertia(m: float, d: np.ndarray) -> np.ndarray:
    return m * (float(d @ d) * np.eye(3) - np.outer(d, d))


@pytest.mark.parametrize("tumbling", [False, True])
def test_the_momentum_a_rigid_grasp_takes_on(spin5: PlanOutcome, tumbling: bool):
    """P, L about the combined CoM and the rate after a rigid grasp, against the target as
    point masses plus the chaser's own momentum (Pinocchio, zero) and its links' inertias.

    The bundled planar target has no drift and no inertia (L is not reported); the tumbling
    case puts a drifting, tumbling 3D body with the same CoM at t_c on the same plan.
    """
    p, traj, rep = spin5.problem, spin5.trajectory, spin5.replay
    capture = p.capture
    t_c = capture.t_c
    if tumbling:
        m0 = capture.motion
        drift = np.array([0.02, -0.01, 0.005])
        motion = TargetMotion(m0.p0 - drift * t_c, m0.R0, np.array([0.03, -0.02, 0.05]),
                              inertia=np.diag([20.0, 60.0, 75.0]), v=drift)
        capture = replace(capture, motion=motion, grasp=motion.frame(capture.grasp.T_body_frame),
                          mass_kg=80.0, inertia_kgm2=motion.inertia)
    task = replace(p, capture=capture)
    report = capture_report(task, traj, rep)
    m_t = capture.mass_kg
    assert m_t is not None
    m_i, x_i, xd_i = _point_masses(capture.motion, m_t, t_c)
    q, v = _end_state(p, traj, rep)
    model, data = p.chaser.model, p.chaser.model.createData()
    h = pin.computeCentroidalMomentum(model, data, q, v)  # the chaser's, about its CoM
    M = pin.computeTotalMass(model)
    com = np.asarray(pin.centerOfMass(model, data, q))
    P = (m_i[:, None] * xd_i).sum(axis=0) + np.asarray(h.linear)
    assert np.allclose(report.linear_momentum_kg_m_s, P, rtol=1e-9, atol=1e-12)
    if not tumbling:
        assert report.angular_momentum_kg_m2_s is None and report.rate_after_grasp_deg_s is None
        return
    assert np.linalg.norm(P) > 1.0  # 80 kg drifting at 2.3 cm/s
    c = (M * com + m_t * x_i.mean(axis=0)) / (M + m_t)
    L = (m_i[:, None] * np.cross(x_i - c, xd_i)).sum(axis=0) + np.asarray(h.angular) \
        + np.cross(com - c, np.asarray(h.linear))
    assert np.allclose(report.angular_momentum_kg_m2_s, L, rtol=1e-9, atol=1e-9)
    I_c = sum(_point_inertia(m, x - c) for m, x in zip(m_i, x_i, strict=True))
    for m, x, I_own in _chaser_links(p, q):
        I_c = I_c + I_own + _point_inertia(m, x - c)
    # a planar chaser's joined body turns about z only: its rate is L_z / I_zz
    w_after = np.zeros(3)
    w_after[2] = np.rad2deg(L[2] / I_c[2, 2])
    assert np.allclose(report.rate_after_grasp_deg_s, w_after, rtol=1e-9, atol=1e-9)
    # the combined body at that rate carries L (and the target's rate is not it)
    (_,), (w_t,) = capture.motion.twist(t_c)
    assert np.linalg.norm(np.deg2rad(w_after) - w_t) > 0.1 * np.linalg.norm(w_t)


def test_a_planar_targets_moment_gives_its_angular_momentum(spin5: PlanOutcome) -> None:
    """A planar target's ``inertia`` (I_zz): L_z about the joint CoM and the rate after a grasp.

    The target as four point masses on a ring in the plane (I_zz = m·d²) plus the chaser's own
    momentum (zero) and its links' moments about z.
    """
    from ffplan.scenario import parse_scenario

    data = tomllib.loads((CAPTURE / "planar_spin_5.toml").read_text())
    data["target"]["inertia"] = 12.0
    sc = parse_scenario(data, CAPTURE / "planar_spin_5.toml")
    assert sc.target is not None and sc.target.table()["inertia"] == 12.0
    p, traj, rep = spin5.problem, spin5.trajectory, spin5.replay
    capture = replace(p.capture, inertia_kgm2=sc.target.inertia_kgm2)
    report = capture_report(replace(p, capture=capture), traj, rep)
    m_t, t_c = capture.mass_kg, capture.t_c
    (p_t,), _ = capture.motion.pose(t_c)
    (v_t,), (w_t,) = capture.motion.twist(t_c)
    d = np.sqrt(12.0 / m_t)
    ring = p_t + d * np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], dtype=float)
    xd = v_t + np.cross(w_t, ring - p_t)
    q, v = _end_state(p, traj, rep)
    model, data_ = p.chaser.model, p.chaser.model.createData()
    h = pin.computeCentroidalMomentum(model, data_, q, v)
    M = pin.computeTotalMass(model)
    com = np.asarray(pin.centerOfMass(model, data_, q))
    c = (M * com + m_t * p_t) / (M + m_t)
    L = (m_t / 4 * np.cross(ring - c, xd)).sum(axis=0) + np.asarray(h.angular) \
        + np.cross(com - c, np.asarray(h.linear))
    assert report.angular_momentum_kg_m2_s is not None
    assert np.allclose(report.angular_momentum_kg_m2_s, L, rtol=1e-9, atol=1e-9)
    assert abs(L[2]) > 1.0 and np.allclose(L[:2], 0.0, atol=1e-9)
    I_zz = sum(m_t / 4 * float(np.sum((x - c)[:2] ** 2)) for x in ring)
    for m, x, I_own in _chaser_links(p, q):
        I_zz += I_own[2, 2] + m * float(np.sum((x - c)[:2] ** 2))
    assert report.rate_after_grasp_deg_s is not None
    assert np.allclose(report.rate_after_grasp_deg_s, [0.0, 0.0, np.rad2deg(L[2] / I_zz)],
                       rtol=1e-9, atol=1e-9)


@pytest.fixture(scope="module")
def spin5_run(spin5: PlanOutcome, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_run(spin5, tmp_path_factory.mktemp("capture") / "run")


def test_verify_simulates_the_planned_capture(spin5: PlanOutcome, spin5_run: Path):
    """``verify`` (the PD-tracked torques) meets the grasp within the capture tolerances."""
    result = verify_run(spin5_run)
    tol = spin5.problem.capture.tolerances
    assert result.ok and capture_met(spin5.problem, result.report)
    assert result.report["capture_relative_position_m"] <= tol.position_m
    assert result.report["capture_relative_velocity_m_s"] <= tol.velocity_m_s
    assert "capture_relative_attitude_deg" not in result.report  # a position capture


def test_verify_refuses_a_retimed_run(spin5: PlanOutcome, tmp_path: Path):
    """The path written with σ × 1.1: the simulation tracks it to the same wrong velocity."""
    retimer = Retimer(spin5)
    timing = replace(retimer.timing, sigma=1.1 * retimer.timing.sigma)
    traj, rep = retimer.trajectory(timing)
    p = spin5.problem
    out = replace(spin5, trajectory=traj, replay=rep,
                  summary=summarize(p, spin5.solution, traj, rep, 0.0))
    result = verify_run(write_run(out, tmp_path / "retimed"))
    assert not result.ok and not capture_met(p, result.report)
    (v_g,), _ = p.capture.grasp.twist(np.array([p.capture.t_c]))
    expect = (retimer.end_rate_factor(timing) - 1.0) * float(np.linalg.norm(v_g))
    assert result.report["capture_relative_velocity_m_s"] == pytest.approx(expect, rel=0.05)
    assert result.report["capture_relative_position_m"] <= p.capture.tolerances.position_m


def test_a_torque_error_the_tracking_cannot_absorb_misses_the_capture(spin5: PlanOutcome):
    """Feed-forward torques scaled by 1 + ε: the PD loop leaves a miss that grows with ε
    (about linearly for small ε); at ε = 0.5 the simulated capture is not met.

    (At ε = 0.05 the loop keeps the miss well inside the tolerance.)
    """
    p, traj, rep = spin5.problem, spin5.trajectory, spin5.replay
    misses = {}
    for eps in (0.05, 0.5):
        ref = TorqueReference(traj.t, traj.theta, traj.dtheta, (1.0 + eps) * traj.tau)
        sim = simulate_torques(p.chaser, rep.q[0], np.zeros(p.chaser.model.nv), ref)
        misses[eps] = simulated_capture(p, sim.q[-1], sim.v[-1], float(sim.t[-1]))
    small, large = misses[0.05], misses[0.5]
    assert not capture_met(p, large)
    assert large["capture_relative_velocity_m_s"] > p.capture.tolerances.velocity_m_s
    ratio = large["capture_relative_velocity_m_s"] / small["capture_relative_velocity_m_s"]
    assert ratio == pytest.approx(10.0, rel=0.2)
