"""The chaser's rigid bodies as the compiled planar forward-dynamics kernel takes them.

The kernel (:mod:`ffplan.dynamics._aba_planar`) cannot take a Pinocchio model: this module
reads, once per model, what the articulated-body algorithm needs (each body's parent, joint
placement, joint axis and spatial inertia) into flat arrays. The base is body 0, at the origin
with the identity attitude (the free-floating dynamics with zero base wrench do not depend on
the base pose when the base velocity is in the base frame); arm joint k is body k + 1, in
Pinocchio's (topological) order.

A planar chaser whose arm moves in the base plane (every revolute joint about ±z, every
prismatic joint along the plane, every placement a turn about z) is written in 2D spatial
algebra: motion (ω, vx, vy), inertias 3 × 3 (mass, CoM x, y and the moment about z are all of
the inertia that planar motion sees). Any other chaser is left to Pinocchio's ABA.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.robot.chaser import ChaserModel

#: joint codes of the kernels
REVOLUTE, PRISMATIC = 1, 2
_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
_TOL = 1e-12  # a placement or axis within this of the plane counts as planar


def _joint_axis(joint: object) -> tuple[int, FloatArray]:
    """(REVOLUTE | PRISMATIC, unit axis in the joint frame) of a 1-DoF Pinocchio joint."""
    name = joint.shortname()  # type: ignore[attr-defined]
    kind = REVOLUTE if name.startswith("JointModelR") else PRISMATIC
    if name.endswith("Unaligned"):
        axis: FloatArray = np.asarray(joint.extract().axis,  # type: ignore[attr-defined]
                                      dtype=np.float64)
        return kind, axis / float(np.linalg.norm(axis))
    return kind, np.asarray(_AXES[name[-1]], dtype=np.float64)


@dataclass(frozen=True)
class RigidBodies:
    """Bodies of a chaser for the ABA kernels (body 0 the base, body k + 1 arm joint k).

    Attributes:
        planar: the 2D kernel applies (a planar root and an arm in its plane).
        parent: parent body of each body (−1 for the base), (nb,).
        joint: REVOLUTE or PRISMATIC per body (0 for the base), (nb,).
        planar_frame: per body [placement angle (rad), x (m), y (m), axis x, axis y, axis z]
            of the 2D kernel, (nb, 6).
        inertia3: planar spatial inertia at the body origin, (ω, vx, vy) order, (nb, 3, 3).
    """

    planar: bool
    parent: IntArray
    joint: IntArray
    planar_frame: FloatArray
    inertia3: FloatArray

    @property
    def n_bodies(self) -> int:
        """Number of bodies (base and arm links)."""
        return int(self.parent.shape[0])


def rigid_bodies(chaser: ChaserModel) -> RigidBodies:
    """Read the bodies of ``chaser`` for the kernels (:class:`RigidBodies`)."""
    model = chaser.model
    nb = model.njoints - 1
    parent = np.full(nb, -1, dtype=np.int64)
    joint = np.zeros(nb, dtype=np.int64)
    planar_frame = np.zeros((nb, 6))
    inertia3 = np.zeros((nb, 3, 3))
    planar = bool(chaser.kind.layout.planar_root)  # the kernels' code of a planar root
    for b in range(nb):
        j = b + 1
        inertia = model.inertias[j]
        mass, com = float(inertia.mass), np.array(inertia.lever, dtype=float)
        inertia_com = np.array(inertia.inertia, dtype=float)
        izz = inertia_com[2, 2] + mass * (com[0] ** 2 + com[1] ** 2)
        inertia3[b] = [[izz, -mass * com[1], mass * com[0]], [-mass * com[1], mass, 0.0],
                       [mass * com[0], 0.0, mass]]
        if b == 0:
            continue
        parent[b] = model.parents[j] - 1
        joint[b], axis = _joint_axis(model.joints[j])
        placement = model.jointPlacements[j]
        R, p = np.array(placement.rotation, dtype=float), np.array(placement.translation)
        planar_frame[b] = [math.atan2(R[1, 0], R[0, 0]), p[0], p[1], *axis]
        in_plane_axis = (abs(abs(axis[2]) - 1.0) < _TOL if joint[b] == REVOLUTE
                         else abs(axis[2]) < _TOL)
        planar = planar and abs(R[2, 2] - 1.0) < _TOL and in_plane_axis
    return RigidBodies(planar, parent, joint, planar_frame, inertia3)
