"""What a base kind is: the satellite's attitude group, with its layout, interface and policy.

A base kind is an attitude space in the manner of mink's ``lie/`` (a matrix Lie group with
exp, log and sampling). Every place that differs between a planar satellite (SO(2), yaw ψ)
and a free-flying one (SO(3), a quaternion) asks the kind, or one of its three companions:

* ``kind.layout`` (:class:`~ffplan.bases.layout.BaseLayout`): Pinocchio's root joint, its q
  and v coordinates and the momentum rows it moves;
* ``kind.io`` (:class:`~ffplan.bases.io.BaseIO`): the attitude at the interface (scenario,
  summary, trajectory.csv, tables);
* ``kind.policy`` (:class:`~ffplan.bases.policy.BasePolicy`): defaults that are not geometry.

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

if TYPE_CHECKING:
    from ffplan.bases.io import BaseIO
    from ffplan.bases.layout import BaseLayout
    from ffplan.bases.policy import BasePolicy


class BaseKind(ABC):
    """The attitude group of a satellite base.

    Attributes:
        name: the interface name (``[robot] base``, summary.json ``base``).
        n_coords: attitude coordinates of a state (1 yaw, 4 quaternion).
        tangent_dim: dimension of the rotation algebra (1 or 3), for shapes.
        workspace_dim: dimensions the motion spans (2 planar, 3), for shapes.
        embed_size: length of :meth:`embed` (2: cos/sin; 9: the rotation matrix).
        embed_kind: how the nearest-neighbour kernels turn embeddings into the geodesic.
        rotation_axes: the axes of x, y, z the attitude turns about (planar: z).
        turn_axis: the one axis (0 x, 1 y, 2 z) of the satellite frame and CS_ine that the
            attitude turns about (planar: 2), or None when it turns about every axis.
        layout: where the kind sits in Pinocchio (root joint, q, v, momentum rows).
        io: how its attitudes read and write at the interface.
        policy: its defaults.
    """

    name: str
    n_coords: int
    tangent_dim: int
    workspace_dim: int
    embed_size: int
    embed_kind: str
    rotation_axes: slice
    turn_axis: int | None
    layout: BaseLayout
    io: BaseIO
    policy: BasePolicy

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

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
    def compose(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """The product a·b of elements, broadcasting (R(a·b) = R(a)·R(b))."""

    @abstractmethod
    def inverse(self, g: FloatArray) -> FloatArray:
        """The inverse g⁻¹ of elements (R(g⁻¹) = R(g)ᵀ)."""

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
                ``layout.omega_rows``).
        """

    @abstractmethod
    def normalized_coords(self, c: FloatArray) -> FloatArray:
        """State coordinates (…, n_coords) put back on the group after an integration step."""

    # -- the attitude along a joint path ---------------------------------------------------
    # w0, wh, w1: body rotation increments ω·Δs (…, tangent_dim) at the start, middle and end
    # of each segment of a path, from the momentum map (simulation.replay.segment_rates).
    @abstractmethod
    def rk4_step(self, g: FloatArray, w0: FloatArray, wh: FloatArray, w1: FloatArray
                 ) -> FloatArray:
        """Elements (B, …) after one RK4 step of ġ = g·ω̂ each: g (B, …), w (B, tangent_dim)."""

    @abstractmethod
    def rk4_along(self, g0: FloatArray | float, w0: FloatArray, wh: FloatArray,
                  w1: FloatArray) -> FloatArray:
        """Elements (N, …) at the N samples of one path of N − 1 segments, w (N − 1, d)."""

    @abstractmethod
    def rk4_end(self, g0: FloatArray | float, w0: FloatArray, wh: FloatArray,
                w1: FloatArray) -> FloatArray:
        """Final elements (P, …) of P paths from one start, w (P, N − 1, d)."""
