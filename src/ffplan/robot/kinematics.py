"""Batched forward kinematics of the arm in the satellite (base) frame.

Pinocchio evaluates one configuration per call; the planner needs the system centre of mass
and a few frame positions for hundreds of candidate states at once. This module evaluates the
same kinematic tree (joint placements, axes and body inertias read from the Pinocchio model)
with vectorised numpy over a batch. It is checked against ``pin.forwardKinematics`` in the
tests to round-off.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ffplan._types import BoolArray, FloatArray
from ffplan.bases import BASE_KINDS, BaseKind
from ffplan.robot import _com_kernel as _com
from ffplan.robot import _momentum_kernel as _momentum

_AXES = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]),
         "Z": np.array([0.0, 0.0, 1.0])}


def _skew(a: FloatArray) -> FloatArray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def root_kind(model: pin.Model) -> BaseKind:
    """The base kind whose root joint is the model's joint 1.

    Raises:
        ValueError: joint 1 is the root joint of no base kind.
    """
    name = model.joints[1].shortname()
    for kind in BASE_KINDS.values():
        if kind.layout.root_joint().shortname() == name:
            return kind
    raise ValueError(f"joint 1 of the model is a {name}, the root joint of no base kind")


class BatchKinematics:
    """Forward kinematics of every joint, body CoM and frame, in the base frame, for a batch.

    Args:
        model: Pinocchio model whose joint 1 is the floating root (planar or free-flyer) and
            whose joints 2… are the arm's revolute or prismatic joints.
        kind: the base kind of the root joint (default: the one :func:`root_kind` finds).

    Attributes:
        kind: the base kind: which rows of :meth:`momentum_map` the attitude uses.
    """

    def __init__(self, model: pin.Model, kind: BaseKind | None = None) -> None:
        self.kind = root_kind(model) if kind is None else kind
        self.n_joints = model.njoints - 2
        self.parents = [int(model.parents[j]) for j in range(model.njoints)]
        self.placement_R = [
            np.array(model.jointPlacements[j].rotation) for j in range(model.njoints)
        ]
        self.placement_p = [
            np.array(model.jointPlacements[j].translation) for j in range(model.njoints)
        ]
        self.revolute: list[bool] = []
        self.axis_skew: list[FloatArray] = []
        self.axis: list[FloatArray] = []
        for j in range(2, model.njoints):
            joint = model.joints[j]
            short = joint.shortname()
            if short.endswith("Unaligned"):
                axis = np.array(joint.extract().axis, dtype=float)
            else:
                axis = _AXES[short[-1]]
            self.revolute.append(short.startswith("JointModelR"))
            self.axis.append(axis)
            self.axis_skew.append(_skew(axis))
        self.masses = np.array([model.inertias[j].mass for j in range(1, model.njoints)])
        self.rot_inertias = np.array([model.inertias[j].inertia for j in range(1, model.njoints)])
        # subtree[k, i]: body i (0 = base) moves with arm joint k
        self.subtree = np.zeros((self.n_joints, self.n_joints + 1), dtype=bool)
        for k in range(self.n_joints):
            for i in range(1, self.n_joints + 1):
                j = i + 1
                while j > 1:
                    if j == k + 2:
                        self.subtree[k, i] = True
                        break
                    j = self.parents[j]
        self.levers = np.array([model.inertias[j].lever for j in range(1, model.njoints)])
        self.total_mass = float(self.masses.sum())
        self._com_arrays = (
            np.asarray(self.parents, dtype=np.int64),
            np.array(self.placement_R[2:]).reshape(-1, 3, 3),
            np.array(self.placement_p[2:]).reshape(-1, 3),
            np.array(self.axis_skew).reshape(-1, 3, 3), np.array(self.axis).reshape(-1, 3),
            np.array(self.revolute, dtype=np.bool_), np.ascontiguousarray(self.levers),
            self.masses, self.total_mass)
        self._rot_inertias = np.ascontiguousarray(self.rot_inertias)
        self._izz = np.ascontiguousarray(self.rot_inertias[:, 2, 2])
        # every axis is z (a planar root and an arm of z joints): the momentum map has one row
        self._about_z = self.kind.turn_axis is not None and all(
            model.joints[j].shortname() == "JointModelRZ" for j in range(2, model.njoints)
        )

    def joint_frames(self, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Placement of every joint (index j-1 for Pinocchio joint j ≥ 1) in the base frame.

        Args:
            theta: joint positions, shape (B, n).

        Returns:
            R of shape (B, n+1, 3, 3) and p of shape (B, n+1, 3); entry 0 is the base.
        """
        batch = theta.shape[0]
        R = np.empty((batch, self.n_joints + 1, 3, 3))
        p = np.empty((batch, self.n_joints + 1, 3))
        R[:, 0] = np.eye(3)
        p[:, 0] = 0.0
        for k in range(self.n_joints):
            j = k + 2
            parent = self.parents[j] - 1
            Rp, pp = R[:, parent], p[:, parent]
            R_fixed = Rp @ self.placement_R[j]
            p_joint = pp + Rp @ self.placement_p[j]
            q = theta[:, k]
            if self.revolute[k]:
                K = self.axis_skew[k]
                s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
                R_motion = np.eye(3) + s * K + (1.0 - c) * (K @ K)
                R[:, k + 1] = R_fixed @ R_motion
                p[:, k + 1] = p_joint
            else:
                R[:, k + 1] = R_fixed
                p[:, k + 1] = p_joint + (R_fixed @ self.axis[k]) * q[:, None]
        return R, p

    def center_of_mass_rows(self, theta: FloatArray) -> FloatArray:
        """:meth:`center_of_mass` row by row in compiled code (equal to rounding), (B, 3).

        For many calls on a few rows each (the planner's validity check): the same result
        on any machine and in any batch (:mod:`ffplan.robot._com_kernel`).
        """
        theta = np.ascontiguousarray(theta, dtype=float)
        out = np.empty((theta.shape[0], 3))
        _com.center_of_mass(theta, *self._com_arrays, out)
        return out

    def planar_configurations(self, theta: FloatArray, psi: FloatArray, r_cm: FloatArray,
                              lower: FloatArray, upper: FloatArray
                              ) -> tuple[FloatArray, BoolArray]:
        """Planar base: q (B, 4 + n) placed by the fixed CoM (eq. 18), and eq. 23's limits.

        Row by row in compiled code; q only for the rows within the limits (the others are
        undefined), in the arithmetic of NumPy's ``r_cm − R(ψ)·CoM(θ)``
        (:mod:`ffplan.robot._com_kernel`).
        """
        theta = np.ascontiguousarray(theta, dtype=float)
        q = np.empty((theta.shape[0], 4 + theta.shape[1]))
        ok = np.empty(theta.shape[0], dtype=np.bool_)
        _com.planar_configurations(theta, np.ascontiguousarray(psi, dtype=float), r_cm, lower,
                                   upper, *self._com_arrays, q, ok)
        return q, ok

    def center_of_mass(self, theta: FloatArray) -> FloatArray:
        """System centre of mass in the base frame, shape (B, 3)."""
        R, p = self.joint_frames(theta)
        body_com = p + np.einsum("bjkl,jl->bjk", R, self.levers)
        return np.einsum("bjk,j->bk", body_com, self.masses) / self.total_mass

    def points(self, theta: FloatArray, joint_ids: list[int], offsets: FloatArray) -> FloatArray:
        """Positions in the base frame of points fixed to joints, shape (B, k, 3).

        Args:
            theta: joint positions (B, n).
            joint_ids: Pinocchio joint index of each point (1 = base).
            offsets: point positions in their joint frames, shape (k, 3).
        """
        R, p = self.joint_frames(theta)
        idx = np.asarray(joint_ids) - 1
        return p[:, idx] + np.einsum("bjkl,jl->bjk", R[:, idx], offsets)

    def momentum_map(self, theta: FloatArray) -> FloatArray:
        """Zero-momentum base twist per unit joint rate, in the base frame, shape (B, 6, n).

        v_base = map·θ̇ makes the total linear momentum and the angular momentum about the
        system CoM zero (eq. 19 and the zero angular momentum): with r_i = c_i − c,
        K_w·ω = −K_θ·θ̇ where K_w = Σ I_i + m_i(|r_i|²·1 − r_i r_iᵀ), and v = c × ω − L_θ·θ̇/M.
        Rows are [v (3), ω (3)] like Pinocchio's free-flyer twist.
        """
        theta = np.ascontiguousarray(theta, dtype=float)
        out = np.empty((theta.shape[0], 6, self.n_joints))
        if self._about_z:
            _momentum.momentum_map_about_z(theta, *self._com_arrays, self._izz, self.subtree,
                                           out)
        else:
            _momentum.momentum_map(theta, *self._com_arrays, self._rot_inertias, self.subtree,
                                   out)
        return out

    def momentum_map_numpy(self, theta: FloatArray) -> FloatArray:
        """:meth:`momentum_map` in NumPy (the reference the compiled kernels are tested on)."""
        if self._about_z:
            return self._momentum_map_about_z(theta)
        R, p = self.joint_frames(theta)
        B = theta.shape[0]
        m = self.masses
        c_i = p + np.matmul(R, self.levers[None, :, :, None])[..., 0]
        c = np.tensordot(c_i, m, axes=([1], [0])) / self.total_mass
        r = c_i - c[:, None, :]
        Iw = np.matmul(np.matmul(R, self.rot_inertias[None]), np.swapaxes(R, -1, -2))
        rr = np.sum(r * r, axis=-1)
        mr = r * m[None, :, None]
        K_w = Iw.sum(axis=1) + np.eye(3) * np.sum(rr * m, axis=1)[:, None, None]
        K_w -= np.matmul(np.swapaxes(mr, 1, 2), r)
        L_th = np.empty((B, 3, self.n_joints))
        K_th = np.empty((B, 3, self.n_joints))
        for k in range(self.n_joints):
            sub = self.subtree[k]
            a = np.matmul(R[:, k + 1], self.axis[k])
            ms = m[sub]
            if self.revolute[k]:
                lin = np.cross(a[:, None, :], c_i[:, sub] - p[:, k + 1][:, None, :])
                L_th[:, :, k] = np.tensordot(lin, ms, axes=([1], [0]))
                K_th[:, :, k] = np.matmul(Iw[:, sub].sum(axis=1), a[:, :, None])[..., 0]
                K_th[:, :, k] += np.tensordot(np.cross(r[:, sub], lin), ms, axes=([1], [0]))
            else:
                L_th[:, :, k] = ms.sum() * a
                K_th[:, :, k] = np.cross(np.tensordot(r[:, sub], ms, axes=([1], [0])), a)
        W = -np.linalg.solve(K_w, K_th)
        V = np.cross(c[:, :, None], W, axis=1) - L_th / self.total_mass
        return np.concatenate([V, W], axis=1)

    def _momentum_map_about_z(self, theta: FloatArray) -> FloatArray:
        # every axis is z: only x, y positions and the z inertias enter
        R, p = self.joint_frames(theta)
        B = theta.shape[0]
        m = self.masses
        c_i = (p + np.matmul(R, self.levers[None, :, :, None])[..., 0])[..., :2]
        c = np.tensordot(c_i, m, axes=([1], [0])) / self.total_mass
        r = c_i - c[:, None, :]
        izz = self.rot_inertias[:, 2, 2]
        K_w = izz.sum() + np.sum(m * np.sum(r * r, axis=-1), axis=1)
        out = np.zeros((B, 6, self.n_joints))
        for k in range(self.n_joints):
            sub = self.subtree[k]
            d = c_i[:, sub] - p[:, k + 1][:, None, :2]
            ms = m[sub]
            lx = -np.tensordot(d[..., 1], ms, axes=([1], [0]))
            ly = np.tensordot(d[..., 0], ms, axes=([1], [0]))
            k_th = izz[sub].sum() + np.tensordot(np.sum(r[:, sub] * d, axis=-1), ms,
                                                 axes=([1], [0]))
            w = -k_th / K_w
            out[:, 5, k] = w
            out[:, 0, k] = c[:, 1] * w - lx / self.total_mass
            out[:, 1, k] = -c[:, 0] * w - ly / self.total_mass
        return out
