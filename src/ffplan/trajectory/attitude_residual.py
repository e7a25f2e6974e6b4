"""Final base-attitude error of a joint path and its first variation (exact arrival).

The residual is the base kind's: the yaw difference (planar) or the log map of
q_goal⁻¹ ⊗ q_final (3D, body frame), with the replay's integration scheme. Its Jacobian with
respect to a perturbation Σ c_kj φ_k e_j of the path comes from the variation of Ṙ = R[ω]×,
ω = W(θ)·θ' (:mod:`ffplan.trajectory.attitude_variation`).
"""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import final_attitude
from ffplan.trajectory.attitude_variation import final_variation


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
        """(P, dim) residuals (the kind's) of final attitudes (P,) yaw or (P, 4) quaternions."""
        rows = np.asarray(att, dtype=float).reshape(-1, self.kind.n_coords)
        return np.stack([self.kind.residual(g, self.goal) for g in rows]).reshape(-1, self.dim)

    def __call__(self, theta: FloatArray) -> FloatArray:
        """Residuals of P paths (P, N, n), shape (P, dim)."""
        return self.of_attitude(final_attitude(self.kin, theta, self.att0))

    def jacobian(self, theta: FloatArray, u: FloatArray, phi: FloatArray, dphi: FloatArray,
                 r: FloatArray, h: float = 1e-6) -> FloatArray:
        """Jacobian d residual / d C of θ + Φ·C on the path θ (N, n), shape (dim, K, n).

        The final attitude's variation (:func:`final_variation`, in the final body frame: the
        rotation R = I) through the kind's residual at r.
        """
        return self.kind.residual_variation(r, np.eye(3), final_variation(self.kin, theta, u,
                                                                          phi, dphi, h))
