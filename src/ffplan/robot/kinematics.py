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

from ffplan._types import FloatArray

_AXES = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]), "Z": np.array([0.0, 0.0, 1.0])}


def _skew(a: FloatArray) -> FloatArray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


class BatchKinematics:
    """Forward kinematics of every joint, body CoM and frame, in the base frame, for a batch.

    Args:
        model: Pinocchio model whose joint 1 is the floating root (planar or free-flyer) and
            whose joints 2… are the arm's revolute or prismatic joints.
    """

    def __init__(self, model: pin.Model) -> None:
        self.n_joints = model.njoints - 2
        self.parents = [int(model.parents[j]) for j in range(model.njoints)]
        self.placement_R = [np.array(model.jointPlacements[j].rotation) for j in range(model.njoints)]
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
        self.levers = np.array([model.inertias[j].lever for j in range(1, model.njoints)])
        self.total_mass = float(self.masses.sum())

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
