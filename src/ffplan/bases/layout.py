"""Where a base kind sits in Pinocchio: its root joint, the joint's q and v, the momentum rows.

A kind's group (:class:`~ffplan.bases.kind.BaseKind`) says what an attitude is; its layout
says how Pinocchio stores it: planar q = [x, y, cos ψ, sin ψ, θ…], v = [vx, vy, ω, θ̇…];
free-flyer q = [p, quat, θ…], v = [v, ω, θ̇…] (base frame). ``kind.layout`` is the layout.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np

from ffplan._types import FloatArray

if TYPE_CHECKING:  # Pinocchio is imported where it is used (a fast ``ffplan --help``)
    import pinocchio as pin

    from ffplan.bases.kind import BaseKind


class BaseLayout(ABC):
    """The root joint of a base kind in Pinocchio's coordinates.

    Args:
        group: the kind whose attitudes the root joint carries.

    Attributes:
        nq: configuration coordinates of the root joint.
        nv: velocity coordinates of the root joint.
        momentum_rows: rows of the centroidal momentum [linear xyz, angular xyz] the root can
            change (planar: x, y and the z moment).
        omega_rows: where the angular velocity sits in the root joint's velocity.
        angular_momentum_rows: rows of a 6-row momentum (map) [linear xyz, angular xyz] that
            hold the rotation the attitude has (planar: the z moment).
        planar_root: the root is Pinocchio's planar joint; the compiled RK4 and rigid-body
            kernels branch on it, as they cannot take objects.
    """

    nq: int
    nv: int
    momentum_rows: list[int]
    omega_rows: slice
    angular_momentum_rows: slice
    planar_root: bool

    def __init__(self, group: BaseKind) -> None:
        self.group = group

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

    @abstractmethod
    def root_joint(self) -> pin.JointModel:
        """Pinocchio's root joint of this kind."""

    @abstractmethod
    def root_q(self, position: FloatArray, g: FloatArray) -> FloatArray:
        """Root joint q (…, nq) of a satellite-frame position (…, 3) and attitude g."""

    @abstractmethod
    def split_q(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(position (…, 3), attitude g) of Pinocchio configurations (…, nq_model)."""

    def configuration(self, model: pin.Model, theta: FloatArray, g: FloatArray | float,
                      r_cm: FloatArray) -> FloatArray:
        """Pinocchio q of joints θ and attitude g with the base placed by eq. 18.

        The satellite frame sits where the system centre of mass stays at ``r_cm`` (CS_ine):
        r_s = r_cm − R(g)·c(θ), with c(θ) the CoM in the satellite frame.

        Args:
            model: the chaser's Pinocchio model (root joint of this kind).
            theta: joint positions (n,), rad.
            g: attitude element (a yaw or a quaternion).
            r_cm: fixed system CoM in CS_ine (3,), m.
        """
        import pinocchio as pin

        theta = np.asarray(theta, dtype=float)
        q = np.array(pin.neutral(model), dtype=float)
        q[self.nq :] = theta
        com = np.array(pin.centerOfMass(model, model.createData(), q))
        g = np.asarray(g, dtype=float)
        position = np.asarray(r_cm, dtype=float) - self.group.matrix(g) @ com
        q[: self.nq] = self.root_q(position, g)
        return q


class PlanarLayout(BaseLayout):
    """Pinocchio's planar root: q = [x, y, cos ψ, sin ψ, θ…], v = [vx, vy, ω, θ̇…]."""

    nq = 4
    nv = 3
    momentum_rows = [0, 1, 5]
    omega_rows = slice(2, 3)
    angular_momentum_rows = slice(5, 6)
    planar_root = True

    def root_joint(self) -> pin.JointModel:
        """Pinocchio's planar joint."""
        import pinocchio as pin

        return pin.JointModelPlanar()

    def root_q(self, position: FloatArray, g: FloatArray) -> FloatArray:
        """[x, y, cos ψ, sin ψ] (…, 4)."""
        p, psi = np.asarray(position, dtype=float), np.asarray(g, dtype=float)
        return np.concatenate([p[..., :2], np.cos(psi)[..., None], np.sin(psi)[..., None]],
                              axis=-1)

    def split_q(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(position with z = 0, ψ in (−π, π]) of configurations."""
        q = np.asarray(q, dtype=float)
        p = np.concatenate([q[..., :2], np.zeros(q.shape[:-1] + (1,))], axis=-1)
        return p, np.arctan2(q[..., 3], q[..., 2])


class FreeFlyerLayout(BaseLayout):
    """Pinocchio's free-flyer root: q = [p, quat, θ…], v = [v, ω, θ̇…] in the base frame."""

    nq = 7
    nv = 6
    momentum_rows = [0, 1, 2, 3, 4, 5]
    omega_rows = slice(3, 6)
    angular_momentum_rows = slice(3, 6)
    planar_root = False

    def root_joint(self) -> pin.JointModel:
        """Pinocchio's free-flyer joint."""
        import pinocchio as pin

        return pin.JointModelFreeFlyer()

    def root_q(self, position: FloatArray, g: FloatArray) -> FloatArray:
        """[x, y, z, qx, qy, qz, qw] (…, 7)."""
        return np.concatenate([np.asarray(position, dtype=float), np.asarray(g, dtype=float)],
                              axis=-1)

    def split_q(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(position, quaternion) of configurations."""
        q = np.asarray(q, dtype=float)
        return q[..., :3], q[..., 3:7]
