"""What a base kind is: the satellite's attitude group and the root joint that carries it.

A base kind is an attitude space in the manner of mink's ``lie/`` (a matrix Lie group with
exp, log and sampling), plus the layout of Pinocchio's root joint (its q and v coordinates)
and of the interface (scenario, summary, trajectory.csv). Every place that differs between a
planar satellite (SO(2), yaw ψ) and a free-flying one (SO(3), a quaternion) asks the kind.

Two representations of an attitude are used:

* an *element* ``g``: planar a yaw array (…) in rad, kept unwrapped along a motion; 3D a unit
  quaternion array (…, 4), (x, y, z, w) as in Pinocchio and scipy;
* *state coordinates* ``c``: the same with a trailing coordinate axis, (…, 1) or (…, 4), as
  stored in the planner's states (``c = coords(g)``, ``g = element(c)``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np

from ffplan._types import FloatArray

if TYPE_CHECKING:  # Pinocchio is imported where it is used (a fast ``ffplan --help``)
    import pinocchio as pin


class BaseKind(ABC):
    """The attitude group of a satellite base and the root joint's coordinates.

    Attributes:
        name: the interface name (``[robot] base``, summary.json ``base``).
        nq: configuration coordinates of the root joint.
        nv: velocity coordinates of the root joint.
        n_coords: attitude coordinates of a state (1 yaw, 4 quaternion).
        n_interface: attitude values at the interface (1 yaw, 3 ZYX Euler angles).
        tangent_dim: dimension of the rotation algebra (1 or 3).
        workspace_dim: dimensions the motion spans (2 planar, 3).
        embed_size: length of :meth:`embed` (2: cos/sin; 9: the rotation matrix).
        embed_kind: how the nearest-neighbour kernels turn embeddings into the geodesic.
        momentum_rows: rows of the centroidal momentum [linear xyz, angular xyz] the root can
            change (planar: x, y and the z moment).
        omega_rows: where the angular velocity sits in the root joint's velocity.
        self_collision_default: check self-collision unless the scenario says otherwise.
        kernel_code: the kind as the compiled RK4 kernels take it (they cannot take objects).
        angular_momentum_rows: rows of a 6-row momentum (map) [linear xyz, angular xyz] that
            hold the rotation the attitude has (planar: the z moment).
        rotation_axes: the axes of x, y, z the attitude turns about (planar: z).
    """

    name: str
    nq: int
    nv: int
    n_coords: int
    n_interface: int
    tangent_dim: int
    workspace_dim: int
    embed_size: int
    embed_kind: str
    momentum_rows: list[int]
    omega_rows: slice
    self_collision_default: bool
    kernel_code: bool
    angular_momentum_rows: slice
    rotation_axes: slice

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

    # -- Pinocchio ------------------------------------------------------------------------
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
        position = np.asarray(r_cm, dtype=float) - self.matrix(g) @ com
        q[: self.nq] = self.root_q(position, g)
        return q

    # -- the group ------------------------------------------------------------------------
    @abstractmethod
    def element(self, c: FloatArray) -> FloatArray:
        """Attitude elements g of state coordinates c (…, n_coords)."""

    @abstractmethod
    def coords(self, g: FloatArray | float) -> FloatArray:
        """State coordinates c (…, n_coords) of attitude elements."""

    @abstractmethod
    def identity(self) -> FloatArray:
        """The identity attitude as an element."""

    @abstractmethod
    def matrix(self, g: FloatArray) -> FloatArray:
        """Rotation matrices (…, 3, 3) of elements."""

    @abstractmethod
    def exp(self, xi: FloatArray) -> FloatArray:
        """Elements of tangent vectors (…, tangent_dim), rad (the rotation by ξ)."""

    @abstractmethod
    def log(self, g: FloatArray) -> FloatArray:
        """Tangent vectors (…, tangent_dim) of elements (inverse of :meth:`exp`)."""

    @abstractmethod
    def residual(self, g: FloatArray, goal: FloatArray) -> FloatArray:
        """Attitude residual (tangent_dim,): planar ψ − ψ_goal; 3D log(R_goal⁻¹·R) (body)."""

    def between(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Body-frame rotation (tangent_dim,) that turns attitude a into b."""
        return -self.residual(a, b)

    @abstractmethod
    def distance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Geodesic angle (rad, in [0, π]) between elements, broadcasting."""

    @abstractmethod
    def error_deg(self, g: FloatArray, goal: FloatArray) -> float:
        """Final attitude error in degrees (eq. 27: planar |Δψ| unwrapped; 3D the geodesic)."""

    def unwrap_near(self, g: FloatArray, reference: FloatArray) -> FloatArray:
        """The same attitude as g, as the element closest to ``reference`` (planar: ψ + 2πk)."""
        return np.asarray(g, dtype=float)

    @abstractmethod
    def midpoint(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """The attitude halfway along the geodesic from a to b (planar: the mean yaw)."""

    @abstractmethod
    def interpolate(self, a: FloatArray, b: FloatArray, t: float) -> FloatArray:
        """The attitude a fraction t ∈ [0, 1] along the geodesic a → b (planar: unwrapped)."""

    @abstractmethod
    def rotate_tangent(self, R: FloatArray, v: FloatArray) -> FloatArray:
        """R·v of tangent vectors v (N, tangent_dim, …) by matrices R (N, 3, 3) (planar: v)."""

    @abstractmethod
    def tangent_cross(self, xi: FloatArray, p: FloatArray) -> FloatArray:
        """ξ × p (m, 3, …): points p (m, 3) moved by small rotations ξ (m, tangent_dim, …), rad."""

    @abstractmethod
    def residual_variation(self, r: FloatArray, R: FloatArray, xi: FloatArray) -> FloatArray:
        """Change (tangent_dim, …) of r = residual(g, goal) when g turns by world-frame ξ.

        Args:
            r: the residual at g (tangent_dim,).
            R: g's rotation matrix (3, 3).
            xi: world-frame rotation vectors (tangent_dim, …), rad (3D: J_r⁻¹(r)·Rᵀ·ξ).
        """

    @abstractmethod
    def sample_ball(self, rng: np.random.Generator, center: FloatArray, radius_rad: float,
                    count: int) -> FloatArray:
        """``count`` elements uniform (Haar) within ``radius_rad`` of ``center``."""

    @abstractmethod
    def embed(self, g: FloatArray) -> FloatArray:
        """Euclidean embedding (…, embed_size) whose chord never exceeds the geodesic."""

    @abstractmethod
    def omega_world(self, g: FloatArray, omega_local: FloatArray) -> FloatArray:
        """Angular velocity in CS_ine (…, tangent_dim) of a body one (…, tangent_dim)."""

    @abstractmethod
    def coords_rate(self, c: FloatArray, omega_local: FloatArray) -> FloatArray:
        """Time derivative (…, n_coords) of state coordinates under a body angular velocity.

        Args:
            c: state coordinates (…, n_coords).
            omega_local: body angular velocity (…, tangent_dim), rad/s (the root joint's
                ``omega_rows``).
        """

    @abstractmethod
    def normalized_coords(self, c: FloatArray) -> FloatArray:
        """State coordinates (…, n_coords) put back on the group after an integration step."""

    # -- the interface --------------------------------------------------------------------
    @abstractmethod
    def from_interface(self, attitude: FloatArray) -> FloatArray:
        """The element of an interface attitude ([ψ] or ZYX Euler [yaw, pitch, roll], rad)."""

    def goal_interface(self, goal: FloatArray, start: FloatArray) -> FloatArray:
        """The interface goal attitude as planned for (planar: the turn nearest the start)."""
        return np.asarray(goal, dtype=float)

    @abstractmethod
    def to_interface(self, g: FloatArray) -> list[float]:
        """Interface attitude ([ψ] or ZYX Euler) of an element."""

    @abstractmethod
    def interface_values(self, g: FloatArray) -> FloatArray:
        """Interface attitudes (…, n_interface) of elements (…): :meth:`to_interface` batched."""

    @abstractmethod
    def csv_columns(self) -> list[str]:
        """trajectory.csv columns of the base attitude."""

    @abstractmethod
    def csv_values(self, g: FloatArray) -> FloatArray:
        """trajectory.csv values (N, len(csv_columns)) of elements along a path."""
