"""A capture's timing and matched-velocity rows (issue 25): the quintic against its boundary
conditions and finite differences, the rows' Jacobian against differences of their residual,
and a planned capture (planar_spin_5) whose path meets the rows and whose rows are timed."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ffplan.optimize.capture import (
    SIGMA,
    CaptureRows,
    CaptureTiming,
    capture_timing,
    end_effector_twist_map,
    grasp_twist,
    output_times,
)
from ffplan.optimize.path import SplinePath
from ffplan.optimize.problem import SteerProblem
from ffplan.optimize.steer import SteerOptions, SteerResult
from ffplan.robot.kinematics import BatchKinematics
from ffplan.run.plan import PlanOutcome, plan
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import Problem, load_problem

CAPTURE = Path(__file__).resolve().parents[2] / "models" / "scenarios" / "capture"

timings = st.builds(
    lambda T, wait, sigma: CaptureTiming(T, wait * T, sigma),
    st.floats(1.0, 600.0), st.floats(0.0, 0.75), st.floats(0.0, 2.5))


@settings(max_examples=60, deadline=None)
@given(timings)
def test_the_quintic_starts_at_rest_and_arrives_at_its_end_rate(tm: CaptureTiming):
    """u = u' = u'' = 0 at ``start`` (and before it), u = 1, u' = σ/span, u'' = 0 at T."""
    ends = np.array([tm.start, tm.T])
    u, rate, acc = tm.u(ends), tm.rate(ends), tm.acceleration(ends)
    assert u[0] == 0.0 and rate[0] == 0.0 and acc[0] == 0.0
    assert u[1] == pytest.approx(1.0, abs=1e-14)
    assert rate[1] == pytest.approx(tm.sigma / tm.span, rel=1e-12, abs=1e-15 / tm.span)
    assert acc[1] == pytest.approx(0.0, abs=1e-12 / tm.span**2)
    before = np.linspace(0.0, tm.start, 7)  # the chaser waits at the start
    assert np.all(tm.u(before) == 0.0) and np.all(tm.rate(before) == 0.0)
    assert np.all(tm.acceleration(before) == 0.0)
    assert tm.time(np.array([0.0]))[0] == pytest.approx(tm.start, abs=1e-12 * tm.T)


@settings(max_examples=60, deadline=None)
@given(timings)
def test_rate_and_acceleration_are_the_derivatives_of_the_timing(tm: CaptureTiming):
    """Central differences of u and of du/dt inside (start, T), and u monotone on [0, T]."""
    h = 1e-4 * tm.span
    t = tm.start + tm.span * np.linspace(0.01, 0.99, 99)
    fd_rate = (tm.u(t + h) - tm.u(t - h)) / (2 * h)
    fd_acc = (tm.rate(t + h) - tm.rate(t - h)) / (2 * h)
    # O(h²) truncation: u''' ≤ 60·(|a₃| + |a₄| + |a₅|) / span³ ≈ 2e3 / span³
    assert np.allclose(tm.rate(t), fd_rate, rtol=0.0, atol=1e-5 / tm.span)
    assert np.allclose(tm.acceleration(t), fd_acc, rtol=0.0, atol=1e-5 / tm.span**2)
    dense = tm.u(np.linspace(0.0, tm.T, 20001))
    assert np.all(np.diff(dense) >= 0.0)
    assert dense.min() >= 0.0 and dense.max() <= 1.0 + 1e-15


@pytest.mark.parametrize("sigma", [-0.1, 2.6])
def test_outside_the_stated_sigma_range_the_quintic_overshoots(sigma: float):
    """The docstring's 0 ≤ σ ≤ 2.5 is sharp: beyond it u leaves [0, 1] (not monotone)."""
    tm = CaptureTiming(20.0, 2.0, sigma)
    u = tm.u(np.linspace(tm.start, tm.T, 200001))
    assert u.min() < 0.0 or u.max() > 1.0


@settings(max_examples=60, deadline=None)
@given(timings)
def test_time_inverts_the_timing_after_the_start(tm: CaptureTiming):
    """u(time(u)) = u on [0, 1]; time(u(t)) = t on (start, T] wherever u' > 0 at T.

    At σ = 0 the quintic is flat at T (u = 1 − O(δ³)), so the inverse there is only good to
    eps^(1/3)·span: the time check takes σ ≥ 0.1.
    """
    t = tm.start + tm.span * np.linspace(0.0, 1.0, 2001)[1:]
    u = tm.u(t)
    assert np.allclose(tm.u(tm.time(u)), u, rtol=0.0, atol=1e-13)
    if tm.sigma >= 0.1:
        assert np.allclose(tm.time(u), t, rtol=0.0, atol=1e-9 * tm.T)


def test_output_times_are_uniform_and_bound_the_joint_step():
    """Uniform from 0 to T, at most ``sample_dt`` apart, and rate·Δt·|dθ/du| ≤ the joint step."""
    tm = CaptureTiming(20.0, 5.0)
    for theta_rate in (0.0, 1.0, 10.0):
        t = output_times(tm, 0.01, theta_rate, 4e-3)
        dt = np.diff(t)
        assert t[0] == 0.0 and t[-1] == tm.T and np.allclose(dt, dt[0], rtol=1e-9, atol=0.0)
        assert dt.max() <= 0.01 * (1 + 1e-12)
        peak = float(np.max(tm.rate(np.linspace(tm.start, tm.T, 100001))))
        assert theta_rate * peak * dt.max() <= 4e-3 * (1 + 1e-6)


# --- the matched-velocity rows -------------------------------------------------------------


def _problem_with_rows(name: str, n_free: int = 6) -> tuple[SteerProblem, np.ndarray]:
    """The steering problem of a bundled capture (as steer builds it) and a bent path X."""
    p = load_problem(load_scenario(CAPTURE / f"{name}.toml"), n_threads=1)
    path = SplinePath(p.start_joints, p.goal_joints, n_free, free_end=True)
    prob = SteerProblem(p, path, np.linspace(0.0, 1.0, 41))
    rng = np.random.default_rng(7)
    X = path.straight() + rng.normal(0.0, 0.05, (path.K, p.chaser.n_joints))
    return prob, X


@pytest.mark.parametrize("name", ["planar_spin_5", "panda_spin_3"])
def test_capture_jacobian_matches_finite_differences(name: str):
    """Every entry of CaptureRows.jacobian against central differences of its residual;
    the problem's end-effector rows (pose and capture rows) along random directions."""
    prob, X = _problem_with_rows(name)
    rows = prob.capture
    assert rows is not None
    expect = 2 if name.startswith("planar") else 6  # linear rows; 3D matches the attitude too
    assert rows.rows.size == expect
    J = rows.jacobian(X)
    h = 1e-6
    fd = np.zeros_like(J)
    for k in range(X.size):
        dX = np.zeros(X.size)
        dX[k] = h
        dX = dX.reshape(X.shape)
        fd[:, k] = (rows.residual(X + dX) - rows.residual(X - dX)) / (2 * h)
    assert np.abs(J[:, -X.shape[1]:]).max() > 0.0  # the goal shift moves J*(θ(1))
    assert np.allclose(J, fd, rtol=0.0, atol=1e-6 * max(1.0, np.abs(fd).max()))
    ev = prob.evaluate(X, proximity=False)
    _, J_ee, _ = prob.linearise(ev)
    assert J_ee.shape[0] == ev.r_ee.size and ev.r_ee.size > rows.rows.size
    rng = np.random.default_rng(11)
    for _ in range(2):
        d = rng.normal(0.0, 1.0, X.shape)
        ep, em = (prob.evaluate(X + s * 1e-6 * d, proximity=False) for s in (1, -1))
        fd_ee = (ep.r_ee - em.r_ee) / 2e-6
        assert np.allclose(J_ee @ d.reshape(-1), fd_ee, rtol=0.0,
                           atol=1e-6 * max(1.0, np.abs(fd_ee).max()))


def test_twist_map_gives_the_end_effector_velocity_of_a_joint_motion():
    """J*(θ)·θ̇ is the end effector's velocity along a motion (differences of its position
    over a short step, the satellite turned by the replay): zero momentum, CS_ine."""
    from ffplan.simulation.replay import replay_joint_path

    prob, _ = _problem_with_rows("panda_spin_3")
    task, chaser = prob.task, prob.task.chaser
    kind = chaser.kind
    theta0 = task.goal_joints
    rate = np.random.default_rng(3).normal(0.0, 0.2, theta0.size)
    h = 1e-4
    s = np.linspace(-h, h, 201)
    rep = replay_joint_path(chaser, theta0 + s[:, None] * rate, kind.element(task.start_att),
                            task.r_cm)
    mid = s.size // 2
    v_fd = (rep.ee_position[-1] - rep.ee_position[0]) / (2 * h)
    Jstar = end_effector_twist_map(task, prob.kin, theta0, kind.matrix(rep.att[mid]))
    assert np.allclose(Jstar[:3] @ rate, v_fd, rtol=0.0, atol=1e-6 * np.abs(v_fd).max())


# --- a planned capture -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def planned() -> PlanOutcome:
    """planar_spin_5 planned once (a 5 deg/s spin; the chaser waits before it moves)."""
    return plan(load_scenario(CAPTURE / "planar_spin_5.toml"), n_threads=1)


def _steered(out: PlanOutcome) -> SteerResult:
    steered = out.solution.record(SteerResult)
    assert steered is not None and steered.success and steered.timed is not None
    return steered


def _fitted(p: Problem, steered: SteerResult) -> tuple[SplinePath, np.ndarray]:
    """The plan's spline (the output rows are exactly on it): its variables refitted."""
    path = SplinePath(p.start_joints, steered.goal_joints, int(steered.report["n_free"]),
                      free_end=True)
    X = path.fit(steered.u, steered.theta)
    assert np.abs(path.sample(steered.u).theta(X) - steered.theta).max() < 1e-7
    return path, X


def test_the_planned_path_meets_the_capture_rows(planned: PlanOutcome):
    """At the solved plan the rows' residual is zero (to the fit's accuracy), the timing is
    capture_timing's, and the straight path to the same goal misses the rows."""
    p, steered = planned.problem, _steered(planned)
    task = p.toward(steered.goal_joints)
    kin = BatchKinematics(p.chaser.model, p.chaser.kind)
    path, X = _fitted(p, steered)
    R_goal = p.chaser.kind.matrix(p.chaser.kind.element(p.goal_att))
    rows = CaptureRows(task, kin, path, R_goal)
    twist = np.concatenate(grasp_twist(p.capture))[rows.rows]
    assert rows.timing == capture_timing(task, kin, R_goal)
    assert rows.timing.sigma == SIGMA and rows.timing.T == p.capture.t_c
    assert np.array_equal(rows.timing.u(planned.trajectory.t[:-1]), steered.u[:-1])
    scale = float(np.linalg.norm(rows.target))  # m per unit u
    assert scale > 0.0
    assert np.linalg.norm(rows.residual(X)) < 1e-5 * scale
    assert np.linalg.norm(rows.residual(path.straight())) > 0.05 * scale
    # the same rows with a timing 10 % faster at t_c miss by 10 % of the grasp's twist
    faster = replace(rows.timing, sigma=1.1 * SIGMA)
    assert np.linalg.norm(rows.residual(X) + rows.target - (faster.span / faster.sigma)
                          * twist) == pytest.approx(scale * (1 - 1 / 1.1), rel=1e-4)


def test_the_capture_rows_are_timed_and_wait_at_rest(planned: PlanOutcome):
    """trajectory.csv's rows: at rest at the start joints until ``start``, then moving;
    the rates and accelerations are central differences of the rows; the output samples are
    uniform, ``sample_dt_s`` apart at most, with joint steps within ``max_joint_step_rad``."""
    p, steered, traj = planned.problem, _steered(planned), planned.trajectory
    o = SteerOptions()
    assert traj.timing == "capture" and traj.t[-1] == p.capture.t_c
    dt = np.diff(traj.t)
    assert np.allclose(dt, dt[0], rtol=1e-9, atol=0.0) and dt.max() <= o.sample_dt_s * 1.000001
    assert np.abs(np.diff(traj.theta, axis=0)).max() <= o.max_joint_step_rad
    kin = BatchKinematics(p.chaser.model, p.chaser.kind)
    path, _ = _fitted(p, steered)
    R_goal = p.chaser.kind.matrix(p.chaser.kind.element(p.goal_att))
    start = CaptureRows(p.toward(steered.goal_joints), kin, path, R_goal).timing.start
    assert start > 0.0  # this target is fast: the chaser waits
    waiting = traj.t <= start
    assert np.all(traj.theta[waiting] == p.start_joints) and np.all(traj.dtheta[waiting] == 0)
    assert np.all(np.linalg.norm(traj.dtheta[traj.t > start + 0.1], axis=1) > 0.0)
    assert np.linalg.norm(traj.dtheta[-1]) > 0.0 and np.all(traj.ddtheta[0] == 0.0)
    fd_rate = np.gradient(traj.theta, traj.t, axis=0)[1:-1]
    fd_acc = np.gradient(traj.dtheta, traj.t, axis=0)[1:-1]
    assert np.allclose(traj.dtheta[1:-1], fd_rate, rtol=0.0,
                       atol=1e-4 * np.abs(traj.dtheta).max())
    assert np.allclose(traj.ddtheta[1:-1], fd_acc, rtol=0.0,
                       atol=1e-3 * np.abs(traj.ddtheta).max())
