"""Final base-attitude error of a joint path and its first variation (exact arrival).

The residual is the yaw difference (planar) or the log map of q_goal⁻¹ ⊗ q_final (3D, body
frame), with the replay's integration scheme. Its Jacobian with respect to a perturbation
Σ c_kj φ_k e_j of the path comes from the variation of Ṙ = R[ω]×, ω = W(θ)·θ'.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ffplan._types import FloatArray
from ffplan.bases.rotations import inverse_right_jacobian
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import final_attitude


class AttitudeResidual:
    """Final attitude error of joint paths that start at ``start_att``.

    Args:
        kin: batched kinematics of the chaser.
        start_att, goal_att: yaw (1,) or quaternions (x, y, z, w).
    """

    def __init__(self, kin: BatchKinematics, start_att: FloatArray, goal_att: FloatArray
                 ) -> None:
        self.kin = kin
        self.kind = kin.kind
        self.att0 = self.kind.element(np.asarray(start_att))
        self.goal = np.asarray(goal_att, dtype=float)
        self.dim = self.kind.tangent_dim

    def of_attitude(self, att: FloatArray) -> FloatArray:
        """(P, dim) residual of final attitudes (P,) yaw or (P, 4) quaternions."""
        if self.dim == 1:  # the yaw difference, unwrapped
            return (np.asarray(att) - self.goal[0]).reshape(-1, 1)
        err = Rotation.from_quat(self.goal).inv() * Rotation.from_quat(np.atleast_2d(att))
        return np.asarray(err.as_rotvec()).reshape(-1, 3)

    def __call__(self, theta: FloatArray) -> FloatArray:
        """Residuals of P paths (P, N, n), shape (P, dim)."""
        return self.of_attitude(final_attitude(self.kin, theta, self.att0))

    def jacobian(self, theta: FloatArray, u: FloatArray, phi: FloatArray, dphi: FloatArray,
                 r: FloatArray, h: float = 1e-6) -> FloatArray:
        """Jacobian d residual / d C of θ + Φ·C on the path θ (N, n), shape (dim, K, n).

        First variation of Ṙ = R[ω]×, ω = W(θ)·θ': the final rotation moves by
        δ = ∫ R(1)ᵀR(u)·(φ_k·∂_jW·θ' + φ_k'·W_j) du (body frame, trapezoid rule); ∂_jW by finite
        differences, every joint in one batched call.
        """
        N, n = theta.shape
        pts = np.concatenate([theta[None], theta[None] + h * np.eye(n)[:, None, :]])
        M = self.kin.momentum_map(pts.reshape(-1, n))
        M = M[:, self.kind.layout.angular_momentum_rows].reshape(n + 1, N, self.dim, n)
        W = M[0]
        dtheta = np.gradient(theta, u, axis=0)
        D = np.einsum("jnab,nb->naj", (M[1:] - W[None]) / h, dtheta)  # ∂_jW·θ'
        w = _trapezoid_weights(u)
        if self.dim == 1:  # rotations about z commute: no transport to the final frame
            G = (np.einsum("nk,naj->akj", phi * w[:, None], D)
                 + np.einsum("nk,naj->akj", dphi * w[:, None], W))
            return G
        # R(u) from the node maps (trapezoid increments): J needs no more accuracy than that
        inc = 0.5 * np.einsum("naj,nj->na", W[:-1] + W[1:], np.diff(theta, axis=0))
        steps = Rotation.from_rotvec(inc).as_matrix()
        R = np.empty((N, 3, 3))
        R[0] = np.eye(3)
        for k in range(N - 1):
            R[k + 1] = R[k] @ steps[k]
        Ad = np.einsum("ba,nbc->nac", R[-1], R)
        G = (np.einsum("nab,nk,nbj->akj", Ad, phi * w[:, None], D)
             + np.einsum("nab,nk,nbj->akj", Ad, dphi * w[:, None], W))
        return np.einsum("ab,bkj->akj", inverse_right_jacobian(r), G)


def _trapezoid_weights(u: FloatArray) -> FloatArray:
    """Weights of the trapezoid rule on the nodes u."""
    d = np.diff(u)
    w = np.zeros_like(u)
    w[:-1] += 0.5 * d
    w[1:] += 0.5 * d
    return w
