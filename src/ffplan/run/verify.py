"""Independent check of a run directory: replay its trajectory and measure eq. 26–27.

(a) The joint trajectory of trajectory.csv, linearly interpolated between rows, is replayed as
prescribed motion (the base follows by momentum conservation): final end-effector error
(eq. 26), base attitude error (eq. 27), collisions and joint limits at every row, and the
rows' joint rates and torques against the limits the scenario's timing keeps
(:mod:`ffplan.scenario.limits`).
(b) The torque profile is simulated under forward dynamics with a joint PD loop (Fig. 2):
final errors, joint tracking error, and the drift of momentum and system CoM.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ffplan.dynamics.state import momentum_world
from ffplan.errors import ScenarioError
from ffplan.run.capture import capture_met, simulated_capture
from ffplan.run.metrics import (
    attitude_error_deg,
    clearance_verdict,
    end_effector_error_m,
    within_limits,
)
from ffplan.run.reader import load_run_scenario
from ffplan.run.rundir import read_run, trajectory_columns
from ffplan.scenario.fields import MAX_DURATION_S
from ffplan.scenario.limits import joint_limits
from ffplan.scenario.problem import Problem, load_problem
from ffplan.simulation.forward import TorqueReference, simulate_torques
from ffplan.simulation.replay import ReplayResult, replay_joint_path


@dataclass(frozen=True)
class Verification:
    """Result of :func:`verify_run`."""

    ok: bool
    report: dict[str, Any]


def verify_run(outdir: Path, *, forward: bool = True) -> Verification:
    """Re-simulate a run directory and compare with its scenario's goal and tolerances."""
    outdir = Path(outdir)
    summary, header, rows = read_run(outdir)
    if forward:  # checked before anything is simulated
        _check_forward_length(outdir, float(rows[-1, 0]) if len(rows) else 0.0)
    scenario = load_run_scenario(outdir)
    problem = load_problem(scenario, n_threads=1)
    if problem.base_goal.free:  # the attitude the plan says it reached is its goal
        kind = problem.chaser.kind
        att = kind.coords(kind.io.from_interface(np.asarray(summary.goal_base_attitude)))
        problem = problem.aimed_at(att)
    n = problem.chaser.n_joints

    def cols(name: str) -> np.ndarray:
        return trajectory_columns(outdir / "trajectory.csv", header, rows,
                                  [f"{name}_{i + 1}" for i in range(n)])

    theta = cols("theta")
    kind = problem.chaser.kind
    rep = replay_joint_path(problem.chaser, theta, kind.element(problem.start_att), problem.r_cm)
    verdict = clearance_verdict(problem, theta, rep.q, rows[:, 0])
    free, within = verdict.collision_free, within_limits(problem, theta)
    report: dict[str, Any] = {
        "replay_end_effector_error_m": end_effector_error_m(problem, rep.ee_position[-1]),
        "replay_base_attitude_error_deg": attitude_error_deg(problem, kind.coords(rep.att[-1])),
        "collision_free": free,
        "within_joint_limits": within,
        "start_matches": bool(np.allclose(theta[0], problem.start_joints, atol=1e-9)),
    }
    moving = {ob.name for ob in problem.scene.obstacles if ob.on_target}
    if moving:  # the obstacles on the target, at the rows' times (the continuous verdict)
        report["min_distance_moving_obstacles_m"] = min(
            o.min_distance_m for o in verdict.obstacles if o.name in moving)
    dtheta, tau = cols("dtheta"), cols("tau")
    report.update(joint_limits(scenario, problem.chaser).report(dtheta, tau))
    if forward:
        report.update(_forward(problem, rep, rows[:, 0], theta, dtheta, tau))
    ok = (report["replay_end_effector_error_m"] <= scenario.tol_end_effector_m
          and report["replay_base_attitude_error_deg"] <= scenario.tol_attitude_deg
          and free and within and report["start_matches"] and report["within_timing_limits"])
    if problem.capture is not None and forward:  # the simulated capture against the grasp
        ok = ok and capture_met(problem, report)
    report["within_tolerance"] = ok
    report["summary_end_effector_error_m"] = summary.final_end_effector_error_m
    report["summary_base_attitude_error_deg"] = summary.final_base_attitude_error_deg
    return Verification(ok, report)


def _check_forward_length(outdir: Path, duration_s: float) -> None:
    """Refuse, before it starts, a torque simulation longer than the scenario's bound."""
    if not duration_s <= MAX_DURATION_S:
        raise ScenarioError(
            f"{outdir / 'trajectory.csv'}: the trajectory lasts {duration_s:g} s; verify "
            f"simulates its torques at 1 ms steps for at most {MAX_DURATION_S:g} s (the "
            "bound of [trajectory] duration); use --no-forward to replay the joints only")


def _forward(problem: Problem, rep: ReplayResult, t: np.ndarray, theta: np.ndarray,
             dtheta: np.ndarray, tau: np.ndarray) -> dict[str, float]:
    """Simulate the torques (PD-tracked) from the start: final errors, momentum, CoM drift.

    A capture: the simulated end effector against the grasp frame at t_c, the target's
    motion taken from the scenario (:func:`~ffplan.run.capture.simulated_capture`).
    """
    chaser = problem.chaser
    kind, n = chaser.kind, chaser.n_joints
    sim = simulate_torques(chaser, rep.q[0], np.zeros(chaser.model.nv),
                           TorqueReference(t, theta, dtheta, tau))
    q_end = sim.q[-1]
    data = chaser.model.createData()
    pin.framesForwardKinematics(chaser.model, data, q_end)
    ee_fwd = np.array(data.oMf[chaser.ee_frame_id].translation)
    att_fwd = kind.unwrap_near(kind.layout.split_q(q_end)[1], rep.att[-1])
    every = range(0, len(sim.t), max(1, len(sim.t) // 200))
    momenta = np.array([momentum_world(chaser, sim.q[k], sim.v[k]) for k in every])
    coms = np.array([np.array(pin.centerOfMass(chaser.model, data, sim.q[k])) for k in every])
    tracked = np.array([np.interp(sim.t, t, theta[:, j]) for j in range(n)]).T
    capture = {} if problem.capture is None else simulated_capture(
        problem, sim.q[-1], sim.v[-1], float(sim.t[-1]))
    return {
        **capture,
        "forward_end_effector_error_m": end_effector_error_m(problem, ee_fwd),
        "forward_base_attitude_error_deg": attitude_error_deg(problem, kind.coords(att_fwd)),
        "forward_max_joint_tracking_error_rad": float(np.max(np.abs(
            sim.q[:, chaser.nq_base :] - tracked))),
        "forward_max_momentum": float(np.max(np.abs(momenta))),
        "forward_max_com_drift_m": float(np.max(np.linalg.norm(coms - problem.r_cm, axis=1))),
    }
