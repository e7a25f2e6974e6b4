"""Replay a joint trajectory as prescribed motion: the base follows by momentum conservation.

With zero linear and angular momentum the base twist is v_b = −A_b⁻¹A_θ(θ)·θ̇ (centroidal
momentum matrix, base frame), so the attitude change depends only on the joint path. Between
samples the joints move linearly (the contract of trajectory.csv); along each segment the
attitude ODE Ṙ = R·[ω]×, ω = M_ω(θ(s))·Δθ is integrated with one RK4 step in the segment
parameter s ∈ [0, 1] (momentum map at s = 0, ½, 1; Simpson's rule for the planar yaw). The base
position follows from the fixed system CoM (eq. 18).

The momentum map is evaluated for all samples at once with :class:`BatchKinematics`;
:func:`integrate_attitude_reference` is the same scheme with one Pinocchio call per sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffplan._types import FloatArray
from ffplan.dynamics.state import momentum_map
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.kinematics import BatchKinematics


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


def segment_rates(kin: BatchKinematics, theta: FloatArray) -> tuple[FloatArray, FloatArray,
                                                                     FloatArray]:
    """Base angular increments ω·Δs at the start, middle and end of every linear segment.

    Args:
        kin: batched kinematics of the chaser.
        theta: joint samples (..., N, n); leading axes are independent paths.

    Returns:
        three arrays (..., N−1, k): k = 1 (planar ω_z) or 3 (body angular velocity).
    """
    theta = np.asarray(theta, dtype=float)
    lead, (N, n) = theta.shape[:-2], theta.shape[-2:]
    d = np.diff(theta, axis=-2)
    mid = 0.5 * (theta[..., 1:, :] + theta[..., :-1, :])
    pts = np.concatenate([theta, mid], axis=-2).reshape(-1, n)
    M = kin.momentum_map(pts)
    rows = M[:, kin.kind.layout.angular_momentum_rows]
    rows = rows.reshape(*lead, 2 * N - 1, rows.shape[1], n)
    node, half = rows[..., :N, :, :], rows[..., N:, :, :]
    w0 = np.einsum("...kj,...j->...k", node[..., :-1, :, :], d)
    wh = np.einsum("...kj,...j->...k", half, d)
    w1 = np.einsum("...kj,...j->...k", node[..., 1:, :, :], d)
    return w0, wh, w1


def attitude_along(kin: BatchKinematics, theta: FloatArray, att0: FloatArray | float
                   ) -> FloatArray:
    """Base attitude at every sample of one piecewise-linear joint path.

    Args:
        kin: batched kinematics of the chaser.
        theta: (N, n) joint samples.
        att0: initial yaw (planar) or quaternion (x, y, z, w).

    Returns:
        (N,) yaw or (N, 4) quaternions.
    """
    theta = np.atleast_2d(theta)
    N = theta.shape[0]
    kind = kin.kind
    if N < 2:
        return kind.element(np.asarray(att0, dtype=float).reshape(1, kind.n_coords))
    return kind.rk4_along(att0, *segment_rates(kin, theta))


def final_attitude(kin: BatchKinematics, theta: FloatArray, att0: FloatArray | float
                   ) -> FloatArray:
    """Final base attitude of several joint paths at once (same scheme as :func:`attitude_along`).

    Args:
        kin: batched kinematics of the chaser.
        theta: (P, N, n) joint samples of P paths.
        att0: common initial yaw or quaternion.

    Returns:
        (P,) yaw or (P, 4) quaternions.
    """
    return kin.kind.rk4_end(att0, *segment_rates(kin, np.asarray(theta, dtype=float)))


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
    return attitude_along(BatchKinematics(chaser.model, chaser.kind), theta, att0)


def _omega_map(chaser: ChaserModel, theta: FloatArray) -> FloatArray:
    return momentum_map(chaser, theta)[chaser.kind.layout.omega_rows]


def integrate_attitude_reference(
    chaser: ChaserModel, theta: FloatArray, att0: FloatArray | float
) -> FloatArray:
    """:func:`integrate_attitude` with one ``pin.computeCentroidalMap`` per sample (slow).

    One RK4 step per segment of ċ = coords_rate(c, ω) on the state coordinates (for a yaw,
    Simpson's rule), put back on the group after every step.
    """
    theta = np.atleast_2d(theta)
    N = theta.shape[0]
    kind = chaser.kind
    out = np.empty((N, kind.n_coords))
    out[0] = np.asarray(att0, dtype=float).reshape(kind.n_coords)
    m_prev = _omega_map(chaser, theta[0])
    for k in range(N - 1):
        d = theta[k + 1] - theta[k]
        m_half = _omega_map(chaser, 0.5 * (theta[k] + theta[k + 1]))
        m_next = _omega_map(chaser, theta[k + 1])
        w0, wh, w1 = m_prev @ d, m_half @ d, m_next @ d
        c = out[k]
        k1 = kind.coords_rate(c, w0)
        k2 = kind.coords_rate(c + 0.5 * k1, wh)
        k3 = kind.coords_rate(c + 0.5 * k2, wh)
        k4 = kind.coords_rate(c + k3, w1)
        out[k + 1] = kind.normalized_coords(c + (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0)
        m_prev = m_next
    return kind.element(out)


def place_along(chaser: ChaserModel, kin: BatchKinematics, theta: FloatArray, att: FloatArray,
                r_cm: FloatArray) -> ReplayResult:
    """Base pose (eq. 18), end-effector position and configurations for given attitudes."""
    theta = np.atleast_2d(theta)
    N = theta.shape[0]
    kind = chaser.kind
    R = kind.matrix(np.asarray(att))
    frame = chaser.model.frames[chaser.ee_frame_id]
    com = kin.center_of_mass(theta)
    ee_b = kin.points(theta, [int(frame.parentJoint)],
                      np.array([frame.placement.translation]))[:, 0]
    base = np.asarray(r_cm)[None, :] - np.einsum("bij,bj->bi", R, com)
    ee = base + np.einsum("bij,bj->bi", R, ee_b)
    qs = np.tile(chaser.neutral_q(), (N, 1))
    qs[:, chaser.nq_base :] = theta
    qs[:, : kind.layout.nq] = kind.layout.root_q(base, np.asarray(att))
    return ReplayResult(np.asarray(att), base, ee, qs)


def replay_joint_path(
    chaser: ChaserModel, theta: FloatArray, att0: FloatArray | float, r_cm: FloatArray
) -> ReplayResult:
    """Base attitude and position and end-effector position along a joint path."""
    kin = BatchKinematics(chaser.model, chaser.kind)
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    return place_along(chaser, kin, theta, attitude_along(kin, theta, att0), r_cm)
