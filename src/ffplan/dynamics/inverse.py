"""Mass matrix, forward dynamics and the zero-base-wrench inverse dynamics (eq. 13–17)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.robot.chaser import ChaserModel


def mass_matrix(chaser: ChaserModel, q: FloatArray) -> FloatArray:
    """M(q_p) of eq. 15 (Pinocchio's base coordinates: twist in CS_s), via ``pin.crba``."""
    data = chaser.model.createData()
    M = np.array(pin.crba(chaser.model, data, q))
    return np.triu(M) + np.triu(M, 1).T


def forward_dynamics(
    chaser: ChaserModel, q: FloatArray, v: FloatArray, tau_joints: FloatArray
) -> FloatArray:
    """Eq. 17 with F_s = H_s = 0: q̇_v = M⁻¹(Q − C q_v) via ``pin.aba``."""
    data = chaser.model.createData()
    tau = np.zeros(chaser.model.nv)
    tau[chaser.nv_base :] = tau_joints
    return np.array(pin.aba(chaser.model, data, q, v, tau))


def joint_torques(
    chaser: ChaserModel,
    theta: FloatArray,
    dtheta: FloatArray,
    ddtheta: FloatArray,
) -> FloatArray:
    """Joint torques u (eq. 13) that realise θ, θ̇, θ̈ with zero base wrench and momentum.

    The base velocity is that of zero momentum; the base acceleration follows from the first
    rows of eq. 13 (F_s = H_s = 0): M_bb·a_b = −(M_bθ·θ̈ + (C q_v)_b). RNEA gives
    M·[0; θ̈] + C·q_v, CRBA gives M.

    Args:
        chaser: the system.
        theta: (N, n) joint positions (rad).
        dtheta: (N, n) joint rates (rad/s).
        ddtheta: (N, n) joint accelerations (rad/s²).

    Returns:
        (N, n) torques (N·m).
    """
    from ffplan.robot.kinematics import BatchKinematics

    model = chaser.model
    data = model.createData()
    nvb = chaser.nv_base
    theta = np.atleast_2d(theta)
    dtheta = np.atleast_2d(dtheta)
    ddtheta = np.atleast_2d(ddtheta)
    # the zero-momentum base twist of every sample in one batched call (base frame)
    V = BatchKinematics(model, chaser.kind).momentum_map(theta)[:, chaser.kind.layout.momentum_rows]
    v_base = np.einsum("bij,bj->bi", V, dtheta)
    N = theta.shape[0]
    f = np.empty((N, model.nv))
    M_bb = np.empty((N, nvb, nvb))
    M_bj = np.empty((N, nvb, model.nv - nvb))
    a = np.zeros(model.nv)
    v = np.zeros(model.nv)
    q = chaser.neutral_q(theta[0])
    for k in range(N):
        q[chaser.nq_base :] = theta[k]
        v[:nvb], v[nvb:] = v_base[k], dtheta[k]
        a[nvb:] = ddtheta[k]
        f[k] = pin.rnea(model, data, q, v, a)
        M = pin.crba(model, data, q)  # upper triangle filled
        M_bb[k] = M[:nvb, :nvb]
        M_bj[k] = M[:nvb, nvb:]
    upper = np.triu(np.ones((nvb, nvb), dtype=bool), 1)
    M_bb.transpose(0, 2, 1)[:, upper] = M_bb[:, upper]  # mirror the upper triangle
    a_b = -np.linalg.solve(M_bb, f[:, :nvb, None])[..., 0]
    return np.asarray(f[:, nvb:] + np.einsum("kbj,kb->kj", M_bj, a_b))


RK4_REAL_STABILITY = 2.785  # RK4 is stable for h·λ in (−2.785, 0] on the real axis


def damping_gain_limit(chaser: ChaserModel, thetas: FloatArray, t_rk: float) -> float:
    """Largest |G_RRT| for which RK4 at step t_rk keeps u = G·θ̇ damping stable.

    The damping phase is θ̈ ≈ G·H*⁻¹·θ̇ with H* the reduced (zero-momentum) joint inertia,
    H* = M_θθ − M_θb M_bb⁻¹ M_bθ; RK4 needs |G|·t_rk·λmax(H*⁻¹) < 2.785 at every configuration
    visited (evaluated at ``thetas``, shape (K, n)).
    """
    lam = 0.0
    for theta in np.atleast_2d(thetas):
        H = reduced_joint_inertia(chaser, theta)
        lam = max(lam, 1.0 / float(np.linalg.eigvalsh(H).min()))
    return RK4_REAL_STABILITY / (t_rk * lam)


def reduced_joint_inertia(chaser: ChaserModel, theta: FloatArray) -> FloatArray:
    """H* = M_θθ − M_θb M_bb⁻¹ M_bθ (kg·m²): the joint inertia of the zero-momentum system."""
    nb = chaser.nv_base
    M = mass_matrix(chaser, chaser.neutral_q(theta))
    return np.asarray(M[nb:, nb:] - M[nb:, :nb] @ np.linalg.solve(M[:nb, :nb], M[:nb, nb:]))
