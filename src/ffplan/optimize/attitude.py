"""Base attitude along a joint path and its first variation at every sample.

With zero momentum the base turns as Ṙ = R·[ω]×, ω = W(θ)·θ' (body frame, per unit of the path
parameter u; W the angular rows of the momentum map). A perturbation δθ of the path turns the
base at u by the world-frame rotation vector

    ξ(u) = ∫₀ᵘ R(s)·(∂W/∂θ[δθ]·θ' + W·δθ')(s) ds          (R_perturbed = exp([ξ]×)·R)

(planar: the yaw change, the same integral without R). For δθ = Φ·ΔX it is linear in ΔX;
:func:`attitude_variation` returns it at every sample, for all basis columns and joints at once
(the integrand from :func:`ffplan.trajectory.attitude_variation.rate_variation`, which exact
arrival integrates too). The final sample gives the attitude constraint's Jacobian, the others
move the collision witness points.
Everything that differs between SO(2) and SO(3) is asked of the base kind.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffplan._types import FloatArray
from ffplan.bases import BaseKind
from ffplan.optimize.path import Sampled
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import attitude_along
from ffplan.trajectory.attitude_variation import rate_variation


@dataclass(frozen=True)
class PathAttitude:
    """Attitudes along a sampled path.

    Attributes:
        att: (N,) attitude elements: yaw, or (N, 4) quaternions (x, y, z, w).
        R: (N, 3, 3) base rotations in CS_ine.
    """

    att: FloatArray
    R: FloatArray


def path_attitude(kind: BaseKind, kin: BatchKinematics, theta: FloatArray,
                  att0: FloatArray | float) -> PathAttitude:
    """Attitudes along a piecewise-linear joint path (the replay's scheme) from element att0."""
    att = attitude_along(kin, theta, att0)
    return PathAttitude(np.asarray(att), kind.matrix(att))


def attitude_variation(kind: BaseKind, kin: BatchKinematics, node: Sampled, X: FloatArray,
                       mid: Sampled, R: FloatArray, h: float = 1e-6) -> FloatArray:
    """ξ(u_i) per unit ΔX_kj, shape (N, d, K, n), d = tangent_dim, in the world frame.

    Simpson's rule on every segment (the integrand at both nodes and the midpoint, as the
    replay's RK4 samples the momentum map), so ξ is accurate to O(Δu⁴).

    Args:
        kind: the base kind.
        kin: batched kinematics.
        node: the path basis at the N samples u.
        X: the path variables.
        mid: the basis at the N − 1 segment midpoints.
        R: (N, 3, 3) base rotations at the samples.
        h: finite-difference step of ∂W/∂θ (rad).
    """
    N = node.u.size
    theta = np.concatenate([node.theta(X), mid.theta(X)])
    dtheta = np.concatenate([node.dtheta(X), mid.dtheta(X)])
    phi = np.concatenate([node.phi, mid.phi])
    dphi = np.concatenate([node.dphi, mid.dphi])
    W, D = rate_variation(kin, theta, dtheta, h)
    dw = (phi[:, None, :, None] * D[:, :, None, :]
          + dphi[:, None, :, None] * W[:, :, None, :])  # (P, d, K, n) body frame
    R_mid = 0.5 * (R[1:] + R[:-1])  # O(Δu²) on an O(Δu) increment
    dw = kind.rotate_tangent(np.concatenate([R, R_mid]), dw)  # world frame
    f0, f1, fm = dw[: N - 1], dw[1:N], dw[N:]
    du = np.diff(node.u).reshape((-1,) + (1,) * (dw.ndim - 1))
    out = np.zeros((N,) + dw.shape[1:])
    out[1:] = np.cumsum((f0 + 4.0 * fm + f1) * du / 6.0, axis=0)
    return out
