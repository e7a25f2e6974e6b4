"""Replay a joint trajectory as prescribed motion: the base follows by momentum conservation.

With zero linear and angular momentum the base twist is v_b = −A_b⁻¹A_θ(θ)·θ̇ (centroidal
momentum matrix, base frame), so the attitude change depends only on the joint path. Between
samples the joints move linearly (the contract of trajectory.csv); along each segment the
attitude ODE Ṙ = R·[ω]×, ω = M_ω(θ(s))·Δθ is integrated with one RK4 step in the segment
parameter s ∈ [0, 1] (momentum map at s = 0, ½, 1). The base position follows from the fixed
system CoM (eq. 18).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.dynamics.attitude import quat_multiply, quat_to_matrix, yaw_to_matrix
from ffplan.dynamics.state import momentum_map
from ffplan.robot.chaser import ChaserModel


@dataclass(frozen=True)
class ReplayResult:
    """Base and end-effector motion along a joint trajectory.

    Attributes:
        att: base attitude coordinates per sample: yaw (N,) or quaternions (N, 4).
        base_position: (N, 3) satellite frame origin in CS_ine (m).
        ee_position: (N, 3) end-effector position in CS_ine (m).
        q: (N, nq) Pinocchio configurations.
    """

    att: FloatArray
    base_position: FloatArray
    ee_position: FloatArray
    q: FloatArray


def _omega_map(chaser: ChaserModel, theta: FloatArray) -> FloatArray:
    M = momentum_map(chaser, theta)
    return M[2:3] if chaser.base == "planar" else M[3:6]


def integrate_attitude(
    chaser: ChaserModel, theta: FloatArray, att0: FloatArray | float
) -> FloatArray:
    """Base attitude along a piecewise-linear joint path (zero momentum).

    Args:
        chaser: the system.
        theta: (N, n) joint samples.
        att0: initial yaw (planar) or quaternion (x, y, z, w).

    Returns:
        (N,) yaw or (N, 4) quaternions.
    """
    theta = np.atleast_2d(theta)
    N = theta.shape[0]
    planar = chaser.base == "planar"
    out = np.empty(N) if planar else np.empty((N, 4))
    out[0] = att0
    m_prev = _omega_map(chaser, theta[0])
    for k in range(N - 1):
        d = theta[k + 1] - theta[k]
        m_half = _omega_map(chaser, 0.5 * (theta[k] + theta[k + 1]))
        m_next = _omega_map(chaser, theta[k + 1])
        w0, wh, w1 = m_prev @ d, m_half @ d, m_next @ d
        if planar:
            out[k + 1] = out[k] + (w0[0] + 4.0 * wh[0] + w1[0]) / 6.0
        else:
            q = out[k]

            def f(qq: FloatArray, w: FloatArray) -> FloatArray:
                return 0.5 * quat_multiply(qq, np.append(w, 0.0))

            k1 = f(q, w0)
            k2 = f(q + 0.5 * k1, wh)
            k3 = f(q + 0.5 * k2, wh)
            k4 = f(q + k3, w1)
            qn = q + (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
            out[k + 1] = qn / np.linalg.norm(qn)
        m_prev = m_next
    return out


def replay_joint_path(
    chaser: ChaserModel, theta: FloatArray, att0: FloatArray | float, r_cm: FloatArray
) -> ReplayResult:
    """Base attitude and position and end-effector position along a joint path."""
    theta = np.atleast_2d(theta)
    att = integrate_attitude(chaser, theta, att0)
    model = chaser.model
    data = model.createData()
    fid = chaser.ee_frame_id
    N = theta.shape[0]
    base = np.empty((N, 3))
    ee = np.empty((N, 3))
    qs = np.empty((N, model.nq))
    for k in range(N):
        q = chaser.neutral_q(theta[k])
        com = np.array(pin.centerOfMass(model, data, q))
        pin.updateFramePlacement(model, data, fid)
        if chaser.base == "planar":
            R = yaw_to_matrix(att[k])
        else:
            R = quat_to_matrix(att[k])
        p = np.asarray(r_cm) - R @ com
        base[k] = p
        ee[k] = p + R @ np.array(data.oMf[fid].translation)
        if chaser.base == "planar":
            q[0:2], q[2:4] = p[:2], [np.cos(att[k]), np.sin(att[k])]
        else:
            q[0:3], q[3:7] = p, att[k]
        qs[k] = q
    return ReplayResult(att, base, ee, qs)
