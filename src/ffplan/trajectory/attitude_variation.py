"""The first variation of the base attitude along a joint path, from the momentum map.

With zero momentum the base turns as Ṙ = R·[ω]×, ω = W(θ)·θ' (body frame, per unit of the path
parameter u; W the angular rows of the momentum map). A perturbation δθ = Σ_k φ_k·c_k of the
path changes the body rate by

    δω = ∂W/∂θ[δθ]·θ' + W·δθ' = Σ_kj c_kj·(φ_k·∂_jW·θ' + φ_k'·W_j),

and the base ends turned by the integral of δω carried to one frame. :func:`rate_variation`
gives the two pieces of the integrand (∂W/∂θ by finite differences, every joint in one
batched call of the momentum map); the optimiser integrates them with Simpson's rule at every
sample (:func:`ffplan.optimize.attitude.attitude_variation`), exact arrival with the trapezoid
rule to the final attitude only (:func:`final_variation`). What differs between SO(2) and
SO(3) is asked of the base kind.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ffplan._types import FloatArray
from ffplan.robot.kinematics import BatchKinematics


def rate_variation(kin: BatchKinematics, theta: FloatArray, dtheta: FloatArray,
                   h: float = 1e-6) -> tuple[FloatArray, FloatArray]:
    """(W, ∂_jW·θ') at P joint vectors, each (P, d, n), d = the kind's tangent_dim.

    Args:
        kin: batched kinematics (its kind picks the angular momentum rows).
        theta: (P, n) joint angles (rad).
        dtheta: (P, n) their derivatives along the path.
        h: finite-difference step of ∂W/∂θ (rad).

    Returns:
        W[p, a, j], the body rate about axis a per unit of joint j's rate, and
        D[p, a, j] = Σ_b ∂W[p, a, b]/∂θ_j·θ'_b.
    """
    P, n = theta.shape
    kind = kin.kind
    pts = np.concatenate([theta[None], theta[None] + h * np.eye(n)[:, None, :]])
    M = kin.momentum_map(pts.reshape(-1, n))
    M = M[:, kind.layout.angular_momentum_rows].reshape(n + 1, P, kind.tangent_dim, n)
    W = M[0]
    D = np.einsum("jnab,nb->naj", (M[1:] - W[None]) / h, dtheta)  # ∂_jW·θ'
    return W, D


def final_variation(kin: BatchKinematics, theta: FloatArray, u: FloatArray, phi: FloatArray,
                    dphi: FloatArray, h: float = 1e-6) -> FloatArray:
    """The final attitude's change (d, K, n) per unit c_kj, in the final body frame.

    δ = ∫ R(1)ᵀR(u)·(φ_k·∂_jW·θ' + φ_k'·W_j) du by the trapezoid rule on the nodes, R(u) from
    the node maps (trapezoid increments: the Jacobian of a Newton step needs no more accuracy
    than that).

    Args:
        kin: batched kinematics.
        theta: (N, n) the path at the nodes u (N,).
        u: (N,) the path parameter of the nodes.
        phi: (N, K) the perturbation's basis at the nodes.
        dphi: (N, K) its derivative d/du.
        h: finite-difference step of ∂W/∂θ (rad).
    """
    kind = kin.kind
    N = u.size
    W, D = rate_variation(kin, theta, np.gradient(theta, u, axis=0), h)
    w = _trapezoid_weights(u)
    inc = 0.5 * np.einsum("naj,nj->na", W[:-1] + W[1:], np.diff(theta, axis=0))
    rotvec = np.zeros((N - 1, 3))
    rotvec[:, kind.rotation_axes] = inc
    steps = Rotation.from_rotvec(rotvec).as_matrix()
    R = np.empty((N, 3, 3))
    R[0] = np.eye(3)
    for k in range(N - 1):
        R[k + 1] = R[k] @ steps[k]
    # the tangent map v ↦ R(1)ᵀR(u)·v as (N, d, d) matrices (planar: 1, the turns commute)
    d = kind.tangent_dim
    Ad = kind.rotate_tangent(np.einsum("ba,nbc->nac", R[-1], R),
                             np.broadcast_to(np.eye(d), (N, d, d)))
    return (np.einsum("nab,nk,nbj->akj", Ad, phi * w[:, None], D)
            + np.einsum("nab,nk,nbj->akj", Ad, dphi * w[:, None], W))


def _trapezoid_weights(u: FloatArray) -> FloatArray:
    """Weights of the trapezoid rule on the nodes u."""
    d = np.diff(u)
    w = np.zeros_like(u)
    w[:-1] += 0.5 * d
    w[1:] += 0.5 * d
    return w
