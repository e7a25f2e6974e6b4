"""summary.json's ``capture`` block: the end effector against the grasp frame at t_c.

Taken on the written trajectory's last row (t = t_c): the end effector's pose from its
replay (the attitude integrated along the rows) and its twist from the rows' joint rates
through the zero-momentum map; the grasp frame's pose and twist from the target's own motion.

The momentum the target brings (with ``[target] mass``): the chaser has none (it starts at
rest with zero momentum and keeps it), so the combined system's linear momentum is
P = m_t·v_t and, with ``[target] inertia`` I_t too, its angular momentum about the combined
centre of mass c is L = R·I_t·Rᵀ·ω_t + m_t·(p_t − c) × v_t (without an inertia the spin's
share is unknown: L and the rate after the grasp are not reported). After a rigid grasp the
two are one rigid body (the arm's joints locked): its CoM moves
at P / (M + m_t) and it turns at ω = I_c⁻¹·L, I_c the combined inertia about c (the chaser's
composite inertia at its capture configuration, by Pinocchio's CCRBA, and the target's, both
moved to c): the satellite's angular rate right after the grasp.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.dynamics.state import configuration
from ffplan.optimize.capture import end_effector_twist_map
from ffplan.planning.failures import Failure
from ffplan.robot.ik import end_effector_pose
from ffplan.robot.kinematics import BatchKinematics
from ffplan.run.capture_record import CaptureReport
from ffplan.simulation.replay import ReplayResult
from ffplan.task import CaptureGoal, Task
from ffplan.trajectory import TimedTrajectory


@dataclass(frozen=True)
class CaptureMissed(Failure):
    """The end effector does not meet the grasp frame at t_c within the capture tolerances."""

    what: str
    value: float
    tolerance: float
    unit: str

    def __str__(self) -> str:
        return (f"capture: relative {self.what} {self.value:.4g} {self.unit} at t_c exceeds "
                f"the tolerance {self.tolerance} {self.unit}")


@dataclass(frozen=True)
class CaptureOffTime(Failure):
    """The trajectory does not end at t_c (a still target's path timed longer by its limits)."""

    t_end_s: float
    t_c_s: float

    def __str__(self) -> str:
        return (f"capture: the motion ends at {self.t_end_s:.6g} s, not at [goal] capture_time "
                f"{self.t_c_s:g} s ([limits] need a longer motion)")


def _floats(x: FloatArray) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(x).reshape(-1))


def capture_report(task: Task, traj: TimedTrajectory, replay: ReplayResult) -> CaptureReport:
    """The ``capture`` block of a capture task's finished trajectory."""
    capture = task.capture
    assert capture is not None
    chaser, kind = task.chaser, task.chaser.kind
    R_base = kind.matrix(replay.att[-1])
    theta = traj.theta[-1]
    position, rotation, _ = end_effector_pose(chaser, theta, R_base, task.r_cm)
    kin = BatchKinematics(chaser.model, kind)
    twist = end_effector_twist_map(task, kin, theta, R_base) @ traj.dtheta[-1]
    t = np.array([float(traj.t[-1])])
    (p_g,), (R_g,) = capture.grasp.pose(t)
    (v_g,), (w_g,) = capture.grasp.twist(t)
    dim = kind.workspace_dim
    rel_w = twist[3:] - w_g
    rel_att = None
    if capture.match_attitude:
        rel_att = float(np.rad2deg(np.linalg.norm(pin.log3(R_g.T @ rotation))))
    momentum = _momentum(task, capture, theta, kind.coords(replay.att[-1]), float(t[0]))
    return CaptureReport(
        t_c_s=float(t[0]), match_attitude=capture.match_attitude,
        relative_position_m=float(np.linalg.norm((position - p_g)[:dim])),
        relative_velocity_m_s=float(np.linalg.norm((twist[:3] - v_g)[:dim])),
        relative_angular_velocity_deg_s=float(np.rad2deg(np.linalg.norm(
            rel_w[kind.rotation_axes]))),
        relative_attitude_deg=rel_att,
        end_effector_position=_floats(position[:dim]), end_effector_velocity=_floats(twist[:dim]),
        end_effector_angular_velocity=_floats(twist[3:]), grasp_position=_floats(p_g[:dim]),
        grasp_velocity=_floats(v_g[:dim]), grasp_angular_velocity=_floats(w_g),
        linear_momentum_kg_m_s=momentum[0], angular_momentum_kg_m2_s=momentum[1],
        rate_after_grasp_deg_s=momentum[2], motion_start_s=_motion_start(traj),
        base_attitude_free=task.base_goal.free)


def _motion_start(traj: TimedTrajectory) -> float:
    """The last time (s) the chaser is still at rest at its start (0: it moves at once)."""
    moving = np.flatnonzero(np.any(traj.dtheta != 0.0, axis=1))
    first = int(moving[0]) if moving.size else traj.t.size
    return float(traj.t[first - 1]) if first > 0 else 0.0


def _momentum(task: Task, capture: CaptureGoal, theta: FloatArray, att: FloatArray,
              t_c: float) -> tuple[tuple[float, ...] | None, ...]:
    """(P, L, ω after a rigid grasp in deg/s) of the combined system (None without a mass)."""
    m_t = capture.mass_kg
    if m_t is None:
        return None, None, None
    motion = capture.motion
    (p_t,), (R_t,) = motion.pose(np.array([t_c]))
    (v_t,), (w_t,) = motion.twist(np.array([t_c]))
    P = m_t * v_t
    if capture.inertia_kgm2 is None:
        return _floats(P), None, None
    I_t = R_t @ np.asarray(capture.inertia_kgm2) @ R_t.T
    chaser = task.chaser
    model = chaser.model
    data = model.createData()
    q = configuration(chaser, theta, att, task.r_cm)
    pin.ccrba(model, data, q, np.zeros(model.nv))
    M = float(data.Ig.mass)
    I_chaser = np.asarray(data.Ig.inertia)  # about the chaser's CoM, world-aligned axes
    c = (M * task.r_cm + m_t * p_t) / (M + m_t)
    L = I_t @ w_t + m_t * np.cross(p_t - c, v_t)
    I_c = (I_chaser + _shifted(M, task.r_cm - c) + I_t + _shifted(m_t, p_t - c))
    # the joined body turns about the base kind's axes (planar: z, whose momentum is L_z)
    axes = np.arange(3)[task.chaser.kind.rotation_axes]
    w_after = np.zeros(3)
    w_after[axes] = np.linalg.solve(I_c[np.ix_(axes, axes)], L[axes])
    return _floats(P), _floats(L), _floats(np.rad2deg(w_after))


def _shifted(m: float, d: FloatArray) -> FloatArray:
    """The inertia of a point mass m at offset d (the parallel-axis term)."""
    return np.asarray(m * (np.dot(d, d) * np.eye(3) - np.outer(d, d)))


def capture_failures(task: Task, report: CaptureReport) -> list[Failure]:
    """The capture tolerances a report misses."""
    capture = task.capture
    assert capture is not None
    tol = capture.tolerances
    checks = [("position", report.relative_position_m, tol.position_m, "m"),
              ("velocity", report.relative_velocity_m_s, tol.velocity_m_s, "m/s")]
    if capture.match_attitude:
        assert report.relative_attitude_deg is not None
        checks += [("angular velocity", report.relative_angular_velocity_deg_s,
                    tol.angular_velocity_deg_s, "deg/s"),
                   ("attitude", report.relative_attitude_deg, tol.attitude_deg, "deg")]
    missed: list[Failure] = [CaptureMissed(what, value, limit, unit)
                             for what, value, limit, unit in checks if not value <= limit]
    if not abs(report.t_c_s - capture.t_c) <= 1e-9 * max(1.0, capture.t_c):
        missed.append(CaptureOffTime(report.t_c_s, capture.t_c))
    return missed


def simulated_capture(task: Task, q_end: FloatArray, v_end: FloatArray, t_end: float
                      ) -> dict[str, float]:
    """The capture check of ``verify`` on a simulated end state: end effector against grasp.

    The end effector's pose and twist come from Pinocchio's frame kinematics of the simulated
    configuration and velocity (base twist included: no zero-momentum map is assumed), the
    grasp frame's from the target's motion at ``t_end``.
    """
    capture = task.capture
    assert capture is not None
    chaser = task.chaser
    model, data = chaser.model, chaser.model.createData()
    pin.forwardKinematics(model, data, q_end, v_end)
    pin.updateFramePlacements(model, data)
    frame = data.oMf[chaser.ee_frame_id]
    twist = pin.getFrameVelocity(model, data, chaser.ee_frame_id, pin.LOCAL_WORLD_ALIGNED)
    t = np.array([t_end])
    (p_g,), (R_g,) = capture.grasp.pose(t)
    (v_g,), (w_g,) = capture.grasp.twist(t)
    kind = chaser.kind
    dim = kind.workspace_dim
    rel_w = (np.asarray(twist.angular) - w_g)[kind.rotation_axes]
    out = {"capture_relative_position_m": float(np.linalg.norm(
               (np.asarray(frame.translation) - p_g)[:dim])),
           "capture_relative_velocity_m_s": float(np.linalg.norm(
               (np.asarray(twist.linear) - v_g)[:dim])),
           "capture_relative_angular_velocity_deg_s": float(np.rad2deg(np.linalg.norm(rel_w)))}
    if capture.match_attitude:
        out["capture_relative_attitude_deg"] = float(np.rad2deg(np.linalg.norm(
            pin.log3(R_g.T @ np.asarray(frame.rotation)))))
    return out


def capture_met(task: Task, report: dict[str, float]) -> bool:
    """Whether the simulated capture of ``verify`` is within the capture tolerances."""
    capture = task.capture
    assert capture is not None
    tol = capture.tolerances
    ok = (report["capture_relative_position_m"] <= tol.position_m
          and report["capture_relative_velocity_m_s"] <= tol.velocity_m_s)
    if capture.match_attitude:
        ok = ok and report["capture_relative_angular_velocity_deg_s"] <= \
            tol.angular_velocity_deg_s and \
            report["capture_relative_attitude_deg"] <= tol.attitude_deg
    return bool(ok)

