"""How far any point of a chaser's collision bodies can move when its joints move.

For the free-floating chaser with zero momentum, a point x fixed to body i (base frame) sits in
CS_ine at p = r_CM + R_b·(x(θ) − c(θ)): the system CoM r_CM is fixed (eq. 18), c is the CoM in
the base frame and R_b the base attitude. Along a joint motion θ(s) the point moves by at most

    |dp| ≤ |dR_b|·|x − c| + |dx| + |dc|
         ≤ Σ_k |dθ_k| · (κ_k·ρ_i + [k moves i]·r_ki + γ_k) = Σ_k |dθ_k| · c_ki,

with configuration-independent constants from the model alone (Schwarzer, Saha & Latombe
2005 for the arm's part; the base rotation bound is ours):

* r_ki: distance from joint k's axis to any point of body i ≤ the chain length from joint k's
  origin to body i's frame plus the radius of body i's geometry about its frame (1 for a
  prismatic joint);
* γ_k: the CoM's rate per unit rate of joint k, ≤ Σ_{i moved by k} m_i·ℓ_ki / M (ℓ_ki: from
  the axis to body i's CoM);
* κ_k: the base's angular rate per unit rate of joint k. With zero angular momentum about the
  CoM, I_sys(θ)·ω_b = −h(θ, θ̇), where h = Σ_i m_i (c_i − c) × v_i + I_i ω_i is the momentum of
  the motion relative to the base (the CoM velocity drops out: Σ m_i (c_i − c) = 0). I_sys,
  the locked inertia about the CoM, is ⪰ Σ_i λ_min(I_i)·1 (the parallel-axis terms are ⪰ 0),
  and |h| ≤ Σ_k |θ̇_k| Σ_{i moved by k} (m_i·D_i·ℓ_ki + ‖I_i‖), D_i bounding |c_i − c|;
* ρ_i: bound on |x − c| for the points of body i.

These bounds hold in every configuration, so they hold along the whole continuous motion,
whatever the attitude does between two samples.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.kinematics import BatchKinematics


def geometry_radii(geometry_model: pin.GeometryModel, n_bodies: int) -> FloatArray:
    """(n_bodies,) radius (m) of each body's geometry about its frame origin (0: none)."""
    radii = np.zeros(n_bodies)
    for go in geometry_model.geometryObjects:
        body = int(go.parentJoint) - 1
        if not 0 <= body < n_bodies:
            continue  # an obstacle (fixed to the universe)
        geom = go.geometry
        geom.computeLocalAABB()
        centre = go.placement.act(np.asarray(geom.aabb_center, dtype=float))
        radii[body] = max(radii[body], float(np.linalg.norm(centre)) + float(geom.aabb_radius))
    return radii


class MotionBound:
    """The constants c_ki of the module docstring: point motion of body i per joint k motion.

    Args:
        chaser: the system (its joint placements, limits and inertias).
        geometry_model: the collision geometry (any model whose robot objects hang on the
            chaser's joints).

    Attributes:
        coefficients: (n, n_bodies) c_ki, m/rad (m/m for prismatic joints); body 0 is the
            satellite.
    """

    def __init__(self, chaser: ChaserModel, geometry_model: pin.GeometryModel) -> None:
        kin = BatchKinematics(chaser.model, chaser.kind)
        n = kin.n_joints
        nb = n + 1
        stroke = np.where(kin.revolute, 0.0, np.maximum(np.abs(chaser.lower_limits),
                                                        np.abs(chaser.upper_limits)))
        # chain length from the base frame origin to each body frame (body i: joint i + 1)
        chain = np.zeros(nb)
        for k in range(n):
            j = k + 2
            chain[k + 1] = chain[kin.parents[j] - 1] + np.linalg.norm(kin.placement_p[j]) \
                + stroke[k]
        radius = geometry_radii(geometry_model, nb)
        lever = np.linalg.norm(kin.levers, axis=1)
        c_max = float(np.max(chain + lever))  # |c| ≤ the farthest body CoM
        rho = chain + radius + c_max
        D = chain + lever + c_max
        # from joint k's origin to body i's frame, for the bodies it moves
        origin = np.array([chain[kin.parents[k + 2] - 1] + np.linalg.norm(kin.placement_p[k + 2])
                           for k in range(n)])
        moved = kin.subtree  # (n, nb)
        to_frame = np.clip(chain[None, :] - origin[:, None], 0.0, None)
        prismatic = ~np.asarray(kin.revolute, dtype=bool)
        r = np.where(prismatic[:, None], 1.0, to_frame + radius[None, :])
        ell = np.where(prismatic[:, None], 1.0, to_frame + lever[None, :])
        m = kin.masses
        gamma = np.sum(np.where(moved, m[None, :] * ell, 0.0), axis=1) / kin.total_mass
        inertia_norm = np.linalg.norm(kin.rot_inertias, ord=2, axis=(1, 2))
        spin = np.where(prismatic[:, None], 0.0, inertia_norm[None, :])
        h = np.sum(np.where(moved, m[None, :] * D[None, :] * ell + spin, 0.0), axis=1)
        kappa = h / _locked_inertia_floor(kin)
        self.coefficients = np.where(moved, r, 0.0) + gamma[:, None] + kappa[:, None] \
            * rho[None, :]

    def body_motion(self, dtheta: FloatArray) -> FloatArray:
        """(S, n_bodies) bound (m) on the motion of every body's points for joint steps (S, n)."""
        return np.abs(np.atleast_2d(dtheta)) @ self.coefficients


def _locked_inertia_floor(kin: BatchKinematics) -> float:
    """A lower bound (kg·m²) of the locked inertia about the CoM, about the axes the base turns.

    Planar chasers turn about z: each body's inertia about z (rotations about z keep it); in 3D
    the smallest principal moments.
    """
    inertia = kin.rot_inertias
    z = np.array([0.0, 0.0, 1.0])
    keeps_z = all(np.allclose(a, z) for a in kin.axis) and all(
        np.allclose(Rp @ z, z) for Rp in kin.placement_R[2:])
    if kin.kind.turn_axis is not None and keeps_z:  # every body frame turns about z only
        R = kin.joint_frames(np.zeros((1, kin.n_joints)))[0][0]  # (nb, 3, 3)
        v = np.einsum("bji,j->bi", R, z)  # the z axis in each body frame
        return float(np.sum(np.einsum("bi,bij,bj->b", v, inertia, v)))
    floor = float(np.sum(np.linalg.eigvalsh(inertia)[:, 0]))
    if floor <= 0.0:
        raise ValueError("the chaser's bodies have no rotational inertia: the base's rotation "
                         "cannot be bounded")
    return floor
