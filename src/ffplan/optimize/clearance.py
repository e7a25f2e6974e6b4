"""Clearance constraints: coal signed distances with witness points, and their gradients.

For a pair (a, b) at distance d with unit normal n from a to b (coal's convention), moving the
witness points by dp_a, dp_b changes the distance by −nᵀ(dp_a − dp_b) (envelope theorem for
convex shapes). A point p fixed to body J of the free-floating chaser moves, when the path
moves by δθ and the base turns by the world-frame rotation ξ (see :mod:`.attitude`), by

    dp = ξ × (p − r_CM) + R·(J_p(θ) − J_c(θ))·δθ

(base frame point and CoM Jacobians J_p, J_c: the base shifts so that the system CoM r_CM stays
put, eq. 18, so the turn ξ acts about r_CM). Obstacles do not move with the joints. The
Jacobians come from the joint frames of :class:`BatchKinematics` (revolute: a_k × (p − o_k);
prismatic: a_k), for every constraint row at once.

Obstacles on a moving target (``CollisionScene.moving``) are placed at each sample's time; the
path gradient stays the chaser's (their motion does not depend on the joints); a row carries its
time and the velocity v_b of the obstacle's witness point (∂d/∂t = nᵀ·v_b, joints held).

coal 3.0.3's penetration depth is unreliable for cylinders (measured against MuJoCo: off by
up to 0.31 m, sometimes −1.8e308, while its separation distances agree to 2e-8 m): the optimiser
sees every cylinder as the circumscribed 24-sided prism
(:func:`ffplan.collision.distance.distance_geometry`: a convex hull, so GJK/EPA give reliable
depths and normals; it contains the cylinder, so its distances are a little conservative), and
distances below ``-PENETRATION_CAP`` are capped there.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin

from ffplan._types import BoolArray, FloatArray, IntArray
from ffplan.collision.distance import configuration_times, distance_geometry
from ffplan.collision.scene import CollisionScene
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.motion_bound import geometry_radii

#: deepest penetration (m) taken at face value
PENETRATION_CAP = 0.05
#: a pair is computed where its bound is within this of the activation distance (m): GJK's
#: distances are accurate to ~1e-8 m
LIPSCHITZ_TOL_M = 1e-6
#: the bounds' reference is renewed when more than this fraction of the pair distances would
#: have to be computed from it
REFRESH_FRACTION = 0.5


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
        time: (m,) the time of each row (s), or None (no obstacle moves).
        velocity_b: (m, 3) CS_ine velocity (m/s) of b where on a moving obstacle (else 0), or None.
    """

    sample: IntArray
    pair: IntArray
    distance: FloatArray
    point_a: FloatArray
    point_b: FloatArray
    normal: FloatArray
    min_per_sample: FloatArray
    time: FloatArray | None = None
    velocity_b: FloatArray | None = None

    def subset(self, rows: IntArray) -> Proximity:
        """The rows ``rows`` (indices into these rows; the per-sample minima stay)."""
        return Proximity(self.sample[rows], self.pair[rows], self.distance[rows],
                         self.point_a[rows], self.point_b[rows], self.normal[rows],
                         self.min_per_sample,
                         None if self.time is None else self.time[rows],
                         None if self.velocity_b is None else self.velocity_b[rows])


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
        #: the obstacles on the target (None: every obstacle is still)
        self.moving = scene.moving
        self.model = scene.chaser.model
        self.data = self.model.createData()
        self.gdata = gm.createData()
        for req in self.gdata.distanceRequests:
            req.enable_signed_distance = True
        self.body_a = self.joint_a - 1  # BatchKinematics body indices (0 = base)
        self.body_b = np.clip(self.joint_b - 1, 0, None)  # (obstacle pairs: unused)
        #: (nb,) radius of each body's geometry about its frame origin (m)
        self.radii = geometry_radii(gm, kin.n_joints + 1)
        #: the reference of the bounds: body placements and every pair's distance there
        self._ref: tuple[FloatArray, FloatArray, FloatArray] | None = None
        self._ref_times: FloatArray | None = None  # and the times there (moving obstacles)
        #: pair distances computed so far (a count, for tests and benchmarks)
        self.queries = 0

    @property
    def n_pairs(self) -> int:
        """Number of pairs."""
        return int(self.joint_a.size)

    def pair_label(self, pair: int) -> str:
        """Names of the two geometries of a pair (the scene's pairs, in the same order)."""
        return self.scene.pair_label(pair)

    def proximity(self, q: FloatArray, active_m: float,
                  frames: tuple[FloatArray, FloatArray] | None = None,
                  times: FloatArray | None = None) -> Proximity:
        """Every pair closer than ``active_m`` at each configuration q (N, nq).

        With ``frames``, the world placements of the bodies at q, a pair is computed only at
        the samples where it can be closer than ``active_m``: its distance at the sample's
        reference (the last configuration of that sample at which every pair was computed)
        less how far the points of its bodies can have moved since (:meth:`_moved`; the
        distance of two convex bodies is 1-Lipschitz in the motion of their points). The rows
        are those of computing every pair; ``min_per_sample`` is exact where it is below
        ``active_m`` and a lower bound above it. A sample's reference is renewed (every pair
        computed there) at the first call after :meth:`reset` or when the number of samples
        changes, and where more than ``REFRESH_FRACTION`` of its pairs would have to be
        computed.

        Obstacles on the moving target are placed where they are at each sample's time; the
        bound of a pair with one also subtracts how far its points can have moved since the
        reference's time, ``speed_bound_m_s``·|t − t_ref| (new times keep the references).

        Args:
            q: (N, nq) configurations.
            active_m: pairs closer than this become rows (m).
            frames: (R (N, nb, 3, 3), p (N, nb, 3)) the world placements of the bodies
                (:class:`BatchKinematics` order, 0 = base) at q, or None (every pair computed).
            times: (N,) the samples' times (s); required when obstacles move.

        Raises:
            ValueError: obstacles move and ``times`` is None, or not one per sample.
        """
        N, P = q.shape[0], self.n_pairs
        t = None if self.moving is None else configuration_times(times, N)
        low = self._lower_bounds(N, frames, t)
        need = low < active_m + LIPSCHITZ_TOL_M
        renew = need.sum(axis=1) > REFRESH_FRACTION * P
        mins = np.min(np.where(need, np.inf, low), axis=1, initial=np.inf)
        prox = self._close_pairs(q, active_m, need, renew, mins, frames, t).proximity(mins)
        return prox if t is None else self._timed(prox, t)

    def _close_pairs(self, q: FloatArray, active_m: float, need: BoolArray, renew: BoolArray,
                     mins: FloatArray, frames: tuple[FloatArray, FloatArray] | None,
                     t: FloatArray | None) -> _Rows:
        """Rows of the pairs ``need`` selects (all where ``renew``: new references); lowers mins."""
        rows = _Rows()
        gm, gd = self.geometry_model, self.gdata
        results = gd.distanceResults
        every = np.arange(self.n_pairs)
        ref = self._ref
        poses = None if self.moving is None or t is None else self.moving.motion.pose(t)
        for i in np.flatnonzero(need.any(axis=1)).tolist():
            if poses is not None and self.moving is not None:
                self.moving.place_at(gm, poses[0][i], poses[1][i])
            pin.updateGeometryPlacements(self.model, self.data, gm, gd, q[i])
            if renew[i]:
                pin.computeDistances(gm, gd)
                d = _capped(np.array([r.min_distance for r in results]))
                ks, res = every, results
                if ref is not None and frames is not None:  # the sample's new reference
                    ref[0][i], ref[1][i], ref[2][i] = frames[0][i], frames[1][i], d
                    if self._ref_times is not None and t is not None:
                        self._ref_times[i] = t[i]
            else:
                ks = np.flatnonzero(need[i])
                res = [pin.computeDistance(gm, gd, k) for k in ks.tolist()]
                d = _capped(np.array([r.min_distance for r in res]))
            self.queries += ks.size
            mins[i] = min(mins[i], float(d.min()))
            for j in np.flatnonzero(d < active_m).tolist():
                rows.add(i, int(ks[j]), float(d[j]), res[int(ks[j]) if renew[i] else j])
        return rows

    def _lower_bounds(self, N: int, frames: tuple[FloatArray, FloatArray] | None,
                      t: FloatArray | None) -> FloatArray:
        """(N, P) lower bounds of the distances from the references (−∞: a new reference)."""
        P = self.n_pairs
        ref = self._ref
        if frames is None or ref is None or ref[0].shape[0] != N:
            self._ref = (np.array(frames[0]), np.array(frames[1]), np.empty((N, P))) \
                if frames is not None else None
            self._ref_times = None if t is None else np.array(t)
            return np.full((N, P), -np.inf)
        low = ref[2] - self._moved(ref[0], ref[1], *frames)
        return low if t is None else low - self._drift(t)

    def _drift(self, t: FloatArray) -> FloatArray:
        """(N, P) how far the moving obstacles' points can have moved since the references."""
        assert self.moving is not None and self._ref_times is not None
        return self.moving.speed_bound_m_s * np.abs(t - self._ref_times)[:, None] \
            * self.moving.pair_moving[None, :]

    def _timed(self, prox: Proximity, t: FloatArray) -> Proximity:
        """The rows with their times and the velocities of their moving witness points b."""
        assert self.moving is not None
        time = t[prox.sample]
        on = self.moving.pair_moving[prox.pair]
        vb = np.zeros_like(prox.point_b)
        if on.any():
            vb[on] = self.moving.point_velocity(prox.point_b[on], time[on])
        return replace(prox, time=time, velocity_b=vb)

    def reset(self) -> None:
        """Compute every pair at every sample at the next call."""
        self._ref = None
        self._ref_times = None

    def _moved(self, R0: FloatArray, p0: FloatArray, R1: FloatArray, p1: FloatArray
               ) -> FloatArray:
        """(N, P) bound on how far the points of each pair's bodies moved between placements.

        A point x of body i (|x| ≤ ρ_i about its frame) moves by |Δp_i + ΔR_i·x| ≤ |Δp_i| +
        ‖ΔR_i‖_F·ρ_i; an obstacle does not move.
        """
        dR = np.sqrt(np.sum((R1 - R0) ** 2, axis=(2, 3)))
        delta = np.linalg.norm(p1 - p0, axis=2) + dR * self.radii[None, :]
        return delta[:, self.body_a] + np.where(self.obstacle_pair[None, :], 0.0,
                                                delta[:, self.body_b])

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


class _Rows:
    """The rows of a :class:`Proximity` as they are found."""

    def __init__(self) -> None:
        self.i: list[int] = []
        self.k: list[int] = []
        self.d: list[float] = []
        self.pa: list[FloatArray] = []
        self.pb: list[FloatArray] = []
        self.n: list[FloatArray] = []

    def add(self, i: int, k: int, d: float, res: Any) -> None:
        """Pair k at sample i, at distance d, from its coal distance result."""
        self.i.append(i)
        self.k.append(k)
        self.d.append(d)
        self.pa.append(np.array(res.getNearestPoint1()))  # copies: coal reuses its results
        self.pb.append(np.array(res.getNearestPoint2()))
        self.n.append(np.array(res.normal))

    def proximity(self, mins: FloatArray) -> Proximity:
        """The rows found and the per-sample minima.

        The normal is the witness points' direction where the pair is apart, coal's normal
        where it touches or overlaps; rows without a usable normal are left out.
        """
        if not self.i:
            e3 = np.zeros((0, 3))
            return Proximity(np.zeros(0, int), np.zeros(0, int), np.zeros(0), e3, e3, e3, mins)
        d = np.array(self.d)
        pa, pb = np.array(self.pa, dtype=float), np.array(self.pb, dtype=float)
        gap = pb - pa
        dist = np.linalg.norm(gap, axis=1)
        apart = (d > 1e-9) & (dist > 1e-12)
        nrm = np.where(apart[:, None], gap / np.where(apart, dist, 1.0)[:, None],
                       np.array(self.n, dtype=float))
        nn = np.linalg.norm(nrm, axis=1)
        keep = nn > 0.5
        return Proximity(np.array(self.i)[keep], np.array(self.k)[keep], d[keep], pa[keep],
                         pb[keep], nrm[keep] / nn[keep, None], mins)


def _capped(d: FloatArray) -> FloatArray:
    """Distances below −PENETRATION_CAP (and NaN) taken as −PENETRATION_CAP."""
    return np.where(np.isfinite(d) & (d > -PENETRATION_CAP), d, -PENETRATION_CAP)
