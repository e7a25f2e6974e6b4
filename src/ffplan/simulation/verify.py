"""Independent check of a run directory: replay its trajectory and measure eq. 26–27.

(a) The joint trajectory of trajectory.csv, linearly interpolated between rows, is replayed as
prescribed motion (the base follows by momentum conservation): final end-effector error
(eq. 26), base attitude error (eq. 27), collisions and joint limits at every row.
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
from ffplan.output import read_run, trajectory_columns
from ffplan.pipeline import attitude_error_deg, check_trajectory, load_problem
from ffplan.run_reader import load_run_scenario
from ffplan.simulation.forward import simulate_torques
from ffplan.simulation.replay import replay_joint_path


@dataclass(frozen=True)
class Verification:
    """Result of :func:`verify_run`."""

    ok: bool
    report: dict[str, Any]


def verify_run(outdir: Path, *, forward: bool = True) -> Verification:
    """Re-simulate a run directory and compare with its scenario's goal and tolerances."""
    outdir = Path(outdir)
    summary, header, rows = read_run(outdir)
    scenario = load_run_scenario(outdir)
    problem = load_problem(scenario, n_threads=1)
    chaser = problem.chaser
    n = chaser.n_joints

    def cols(kind: str) -> np.ndarray:
        return trajectory_columns(outdir / "trajectory.csv", header, rows,
                                  [f"{kind}_{i + 1}" for i in range(n)])

    t = rows[:, 0]
    theta, dtheta, tau = cols("theta"), cols("dtheta"), cols("tau")
    planar = chaser.base == "planar"
    dim = 2 if planar else 3
    att0 = problem.start_att[0] if planar else problem.start_att
    rep = replay_joint_path(chaser, theta, att0, problem.r_cm)
    ee_err = float(np.linalg.norm(rep.ee_position[-1, :dim] - problem.goal_ee[:dim]))
    att_err = attitude_error_deg(chaser, rep.att[-1], problem.goal_att)
    free, within = check_trajectory(problem, theta, rep.q)
    report: dict[str, Any] = {
        "replay_end_effector_error_m": ee_err,
        "replay_base_attitude_error_deg": att_err,
        "collision_free": free,
        "within_joint_limits": within,
        "start_matches": bool(np.allclose(theta[0], problem.start_joints, atol=1e-9)),
    }
    if forward:
        q0 = rep.q[0]
        v0 = np.zeros(chaser.model.nv)
        sim = simulate_torques(chaser, q0, v0, t, theta, dtheta, tau)
        q_end = sim.q[-1]

        data = chaser.model.createData()
        pin.framesForwardKinematics(chaser.model, data, q_end)
        ee_fwd = np.array(data.oMf[chaser.ee_frame_id].translation)
        att_fwd = np.array([np.arctan2(q_end[3], q_end[2])]) if planar else q_end[3:7]
        if planar:
            # unwrap against the replayed attitude
            att_fwd = att_fwd + 2 * np.pi * np.round((rep.att[-1] - att_fwd) / (2 * np.pi))
        momenta = np.array([momentum_world(chaser, sim.q[k], sim.v[k])
                            for k in range(0, len(sim.t), max(1, len(sim.t) // 200))])
        coms = []
        for k in range(0, len(sim.t), max(1, len(sim.t) // 200)):
            coms.append(np.array(pin.centerOfMass(chaser.model, data, sim.q[k])))
        report.update({
            "forward_end_effector_error_m": float(np.linalg.norm(ee_fwd[:dim]
                                                                 - problem.goal_ee[:dim])),
            "forward_base_attitude_error_deg": attitude_error_deg(chaser, att_fwd,
                                                                  problem.goal_att),
            "forward_max_joint_tracking_error_rad": float(np.max(np.abs(
                sim.q[:, chaser.nq_base :] - np.array([np.interp(sim.t, t, theta[:, j])
                                                       for j in range(n)]).T))),
            "forward_max_momentum": float(np.max(np.abs(momenta))),
            "forward_max_com_drift_m": float(np.max(np.linalg.norm(
                np.array(coms) - problem.r_cm, axis=1))),
        })
    ok = (ee_err <= scenario.tol_end_effector_m and att_err <= scenario.tol_attitude_deg
          and free and within and report["start_matches"])
    report["within_tolerance"] = ok
    report["summary_end_effector_error_m"] = summary.get("final_end_effector_error_m")
    report["summary_base_attitude_error_deg"] = summary.get("final_base_attitude_error_deg")
    return Verification(ok, report)
