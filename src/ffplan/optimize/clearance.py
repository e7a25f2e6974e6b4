"""Clearance constraints: coal signed distances with witness points, and their gradients.

For a pair (a, b) at distance d with unit normal n from a to b (coal's convention), moving the
witness points by dp_a, dp_b changes the distance by −nᵀ(dp_a − dp_b) (envelope theorem for
convex shapes). A point p fixed to body J of the free-floating chaser moves, when the path
moves by δθ and the base turns by the world-frame rotation ξ (see :mod:`.attitude`), by

    dp = ξ × (p − r_CM) + R·(J_p(θ) − J_c(θ))·δθ

(base frame point and CoM Jacobians J_p, J_c: the base shifts so that the system CoM r_CM stays
put, eq. 18, so the turn ξ acts about r_CM). Obstacles do not move. The Jacobians come from the
joint frames of :class:`BatchKinematics` (revolute: a_k × (p − o_k); prismatic: a_k), for every
constraint row at once.

coal 3.0.3's penetration depth is unreliable for cylinders (measured against MuJoCo: off by
up to 0.31 m, sometimes −1.8e308, while its separation distances agree to 2e-8 m): the optimiser
sees every cylinder as the circumscribed 24-sided prism
(:func:`ffplan.collision.distance.distance_geometry`: a convex hull, so GJK/EPA give reliable
depths and normals; it contains the cylinder, so its distances are a little conservative), and
distances below ``-PENETRATION_CAP`` are capped there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray, IntArray
from ffplan.collision.distance import distance_geometry
from ffplan.collision.scene import CollisionScene
from ffplan.robot.kinematics import BatchKinematics

#: deepest penetration (m) taken at face value
PENETRATION_CAP = 0.05


@dataclass(frozen=True)
class Proximity:
    """Close pairs along a sampled path.

    Attributes:
        sample: (m,) sample index of each row.
        pair: (m,) collision pair index.
        distance: (m,) signed distance (m).
        point_a, point_b: (m, 3) witness points in CS_ine.
        normal: (m, 3) unit normal from a to b.
        min_per_sample: (N,) smallest distance over all pairs at each sample.
    """

    sample: IntArray
    pair: IntArray
    distance: FloatArray
    point_a: FloatArray
    point_b: FloatArray
    normal: FloatArray
    min_per_sample: FloatArray


class ClearanceModel:
    """Distances of a scene's pairs along a path and their path gradients.

    Args:
        scene: the collision scene (its pairs: links vs obstacles, and self pairs).
        kin: batched kinematics of the chaser.
    """

    def __init__(self, scene: CollisionScene, kin: BatchKinematics) -> None:
        self.scene = scene
        self.kin = kin
        self.kind = scene.chaser.kind
        gm = distance_geometry(scene.geometry_model)
        self.geometry_model = gm
        #: (P,) hard clearance of every pair (m), as the scene sets it
        self.margins = np.asarray(scene.pair_margins, dtype=float)
        objs = gm.geometryObjects
        self.joint_a = np.array([objs[p.first].parentJoint for p in gm.collisionPairs], dtype=int)
        self.joint_b = np.array([objs[p.second].parentJoint for p in gm.collisionPairs],
                                dtype=int)
        self.obstacle_pair = self.joint_b == 0
        self.model = scene.chaser.model
        self.data = self.model.createData()
        self.gdata = gm.createData()
        for req in self.gdata.distanceRequests:
            req.enable_signed_distance = True
        self._far: np.ndarray | None = None
        self._calls = 0

    @property
    def n_pairs(self) -> int:
        """Number of pairs."""
        return int(self.joint_a.size)

    def pair_label(self, pair: int) -> str:
        """Names of the two geometries of a pair (the scene's pairs, in the same order)."""
        return self.scene.pair_label(pair)

    def proximity(self, q: FloatArray, active_m: float, *, refresh_every: int = 5,
                  band_m: float = 0.2) -> Proximity:
        """Every pair closer than ``active_m`` at each configuration q (N, nq).

        Pairs that were farther than ``active_m + band_m`` at every sample of the last full
        evaluation are skipped until the next one (every ``refresh_every`` calls): most pairs
        of a 7-DoF arm are far apart, and the optimiser's steps are small compared with the
        band. The output samples are always checked on every pair (:mod:`.steer`).
        """
        gm, gd = self.geometry_model, self.gdata
        far = self._far
        full = self._calls % refresh_every == 0 or far is None
        self._calls += 1
        if far is None or full:
            for pair in range(self.n_pairs):
                gd.activateCollisionPair(pair)
            active = np.ones(self.n_pairs, dtype=bool)
        else:
            for far_pair in np.flatnonzero(far).tolist():
                gd.deactivateCollisionPair(far_pair)
            active = ~far
        idx = np.flatnonzero(active)
        rows_i, rows_k, rows_d, pa_, pb_, n_ = [], [], [], [], [], []
        mins = np.full(q.shape[0], np.inf)
        closest = np.full(self.n_pairs, np.inf)
        results = gd.distanceResults
        for i, qi in enumerate(q):
            pin.updateGeometryPlacements(self.model, self.data, gm, gd, qi)
            pin.computeDistances(gm, gd)
            d = np.fromiter((results[int(k)].min_distance for k in idx), float, idx.size)
            d = np.where(np.isfinite(d) & (d > -PENETRATION_CAP), d, -PENETRATION_CAP)
            closest[idx] = np.minimum(closest[idx], d)
            if d.size:
                mins[i] = d.min()
            for j in np.flatnonzero(d < active_m):
                res = results[int(idx[j])]
                pa = np.array(res.getNearestPoint1())
                pb = np.array(res.getNearestPoint2())
                gap = pb - pa
                dist = float(np.linalg.norm(gap))
                nrm = gap / dist if d[j] > 1e-9 and dist > 1e-12 else np.array(res.normal)
                nn = float(np.linalg.norm(nrm))
                if not nn > 0.5:
                    continue
                rows_i.append(i)
                rows_k.append(int(idx[j]))
                rows_d.append(float(d[j]))
                pa_.append(pa)
                pb_.append(pb)
                n_.append(nrm / nn)
        if full:
            self._far = closest > active_m + band_m
        if not rows_i:
            e3 = np.zeros((0, 3))
            return Proximity(np.zeros(0, int), np.zeros(0, int), np.zeros(0), e3, e3, e3, mins)
        return Proximity(np.array(rows_i), np.array(rows_k), np.array(rows_d), np.array(pa_),
                         np.array(pb_), np.array(n_), mins)

    def reset(self) -> None:
        """Evaluate every pair at the next call."""
        self._far = None
        self._calls = 0

    def gradients(self, prox: Proximity, theta: FloatArray, R: FloatArray, base: FloatArray,
                  r_cm: FloatArray, phi: FloatArray, xi: FloatArray) -> FloatArray:
        """D distance / dX of every row, shape (m, K, n).

        Args:
            prox: the rows.
            theta: (N, n) joints at the samples.
            R: (N, 3, 3) base rotations.
            base: (N, 3) base positions in CS_ine.
            r_cm: (3,) the fixed system CoM in CS_ine.
            phi: (N, K) basis at the samples.
            xi: (N, d, K, n) attitude variation at the samples (:func:`attitude_variation`).
        """
        s = prox.sample
        Rs, rb = R[s], base[s]
        th = theta[s]
        Rj, pj = self.kin.joint_frames(th)
        com_J = self._com_jacobian(Rj, pj)  # (m, 3, n) base frame
        dpa_th = self._point_jacobian(prox.point_a, self.joint_a[prox.pair], Rs, rb, Rj, pj)
        dpb_th = self._point_jacobian(prox.point_b, self.joint_b[prox.pair], Rs, rb, Rj, pj)
        obstacle = self.obstacle_pair[prox.pair]
        # robot points: dp = ξ × (p − r_CM) + R (J_p − J_c) δθ ; obstacles: dp = 0
        lever = prox.point_a - np.where(obstacle[:, None], np.asarray(r_cm)[None, :],
                                        prox.point_b)
        J_th = dpa_th - np.where(obstacle[:, None, None], com_J, dpb_th)
        J_th = np.einsum("mab,mbj->maj", Rs, J_th)  # (m, 3, n) world frame
        rot = self.kind.tangent_cross(xi[s], lever)  # ξ × lever per column (m, 3, K, n)
        dp = rot + J_th[:, :, None, :] * phi[s][:, None, :, None]
        return np.asarray(-np.einsum("ma,makj->mkj", prox.normal, dp))

    def _point_jacobian(self, points: FloatArray, joints: IntArray, Rs: FloatArray,
                        rb: FloatArray, Rj: FloatArray, pj: FloatArray) -> FloatArray:
        """(m, 3, n) base-frame Jacobian wrt θ of world points fixed to Pinocchio joints."""
        m = points.shape[0]
        n = self.kin.n_joints
        p_b = np.einsum("mba,mb->ma", Rs, points - rb)  # base frame
        J = np.zeros((m, 3, n))
        body = np.clip(joints - 1, 0, None)  # BatchKinematics body index (0 = base)
        for k in range(n):
            moves = self.kin.subtree[k, body] & (joints >= 2)
            if not moves.any():
                continue
            a = Rj[:, k + 1] @ self.kin.axis[k]
            if self.kin.revolute[k]:
                col = np.cross(a, p_b - pj[:, k + 1])
            else:
                col = a
            J[:, :, k] = np.where(moves[:, None], col, 0.0)
        return J

    def _com_jacobian(self, Rj: FloatArray, pj: FloatArray) -> FloatArray:
        """(m, 3, n) Jacobian of the system CoM in the base frame."""
        kin = self.kin
        c_i = pj + np.einsum("mjab,jb->mja", Rj, kin.levers)  # body CoMs (m, n+1, 3)
        m_i = kin.masses
        J = np.zeros((pj.shape[0], 3, kin.n_joints))
        for k in range(kin.n_joints):
            sub = kin.subtree[k]
            a = Rj[:, k + 1] @ kin.axis[k]
            if kin.revolute[k]:
                moment = np.einsum("mja,j->ma", c_i[:, sub] - pj[:, k + 1][:, None, :], m_i[sub])
                J[:, :, k] = np.cross(a, moment) / kin.total_mass
            else:
                J[:, :, k] = a * m_i[sub].sum() / kin.total_mass
        return J
