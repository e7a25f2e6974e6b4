"""The free-flying base: SO(3), unit quaternions (x, y, z, w) inside, ZYX Euler outside."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ffplan._types import FloatArray
from ffplan.bases.kind import BaseKind
from ffplan.bases.rotations import (
    inverse_right_jacobian,
    quat_geodesic,
    quat_rate,
    quat_to_matrix,
    quat_to_zyx,
    sample_rotations_in_ball,
    zyx_to_quat,
)

if TYPE_CHECKING:  # Pinocchio is imported where it is used (a fast ``ffplan --help``)
    import pinocchio as pin


class FreeFlyerBase(BaseKind):
    """Pinocchio's free-flyer root: q = [p, quat, θ…], v = [v, ω, θ̇…] in the base frame."""

    name = "free-flyer"
    nq = 7
    nv = 6
    n_coords = 4
    n_interface = 3
    tangent_dim = 3
    workspace_dim = 3
    embed_size = 9
    embed_kind = "rotation"
    momentum_rows = [0, 1, 2, 3, 4, 5]
    omega_rows = slice(3, 6)
    self_collision_default = True
    kernel_code = False
    angular_momentum_rows = slice(3, 6)
    rotation_axes = slice(0, 3)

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

    def element(self, c: FloatArray) -> FloatArray:
        """The quaternion itself."""
        return np.asarray(c, dtype=float)

    def coords(self, g: FloatArray | float) -> FloatArray:
        """The quaternion itself."""
        return np.asarray(g, dtype=float)

    def identity(self) -> FloatArray:
        """(0, 0, 0, 1)."""
        return np.array([0.0, 0.0, 0.0, 1.0])

    def matrix(self, g: FloatArray) -> FloatArray:
        """Rotation matrices of quaternions."""
        return quat_to_matrix(np.asarray(g, dtype=float))

    def exp(self, xi: FloatArray) -> FloatArray:
        """Quaternion of a rotation vector."""
        from scipy.spatial.transform import Rotation

        return np.asarray(Rotation.from_rotvec(np.asarray(xi, dtype=float)).as_quat())

    def log(self, g: FloatArray) -> FloatArray:
        """Rotation vector of a quaternion."""
        from scipy.spatial.transform import Rotation

        return np.asarray(Rotation.from_quat(np.asarray(g, dtype=float)).as_rotvec())

    def residual(self, g: FloatArray, goal: FloatArray) -> FloatArray:
        """log(R_goal⁻¹·R) as a body rotation vector (3,)."""
        from scipy.spatial.transform import Rotation

        err = Rotation.from_quat(np.asarray(goal, dtype=float).reshape(4)).inv() * \
            Rotation.from_quat(np.asarray(g, dtype=float).reshape(4))
        return np.asarray(err.as_rotvec())

    def distance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Geodesic angle, accurate near zero (:func:`quat_geodesic`)."""
        return quat_geodesic(np.asarray(a, dtype=float), np.asarray(b, dtype=float))

    def error_deg(self, g: FloatArray, goal: FloatArray) -> float:
        """The geodesic angle in degrees."""
        return float(np.rad2deg(self.distance(np.asarray(g).reshape(4), goal)))

    def midpoint(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Half-way slerp (the normalised sum, on the near hemisphere)."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if np.dot(a, b) < 0:
            b = -b
        m = a + b
        return m / np.linalg.norm(m)

    def interpolate(self, a: FloatArray, b: FloatArray, t: float) -> FloatArray:
        """Slerp."""
        from scipy.spatial.transform import Rotation, Slerp

        rots = Rotation.from_quat(np.vstack([a, b]))
        return np.asarray(Slerp([0.0, 1.0], rots)([t]).as_quat()[0])

    def rotate_tangent(self, R: FloatArray, v: FloatArray) -> FloatArray:
        """R·v per leading index."""
        return np.einsum("nab,nb...->na...", R, v)

    def tangent_cross(self, xi: FloatArray, p: FloatArray) -> FloatArray:
        """ξ × p per leading index."""
        xi, p = np.asarray(xi, dtype=float), np.asarray(p, dtype=float)
        return np.cross(xi, p.reshape(p.shape + (1,) * (xi.ndim - 2)), axis=1)

    def residual_variation(self, r: FloatArray, R: FloatArray, xi: FloatArray) -> FloatArray:
        """J_r⁻¹(r)·Rᵀ·ξ (ξ to the body frame, then through the log map's differential)."""
        body = np.einsum("ba,b...->a...", R, xi)
        return np.einsum("ab,b...->a...", inverse_right_jacobian(r), body)

    def sample_ball(self, rng: np.random.Generator, center: FloatArray, radius_rad: float,
                    count: int) -> FloatArray:
        """Haar-uniform rotations in the geodesic ball (:func:`sample_rotations_in_ball`)."""
        return sample_rotations_in_ball(rng, center, radius_rad, count)

    def embed(self, g: FloatArray) -> FloatArray:
        """R/√2 flattened: the chord ‖ΔR‖_F/√2 = 2·sin(Δ/2) ≤ Δ."""
        R = quat_to_matrix(np.asarray(g, dtype=float))
        return R.reshape(R.shape[:-2] + (9,)) / np.sqrt(2.0)

    def omega_world(self, g: FloatArray, omega_local: FloatArray) -> FloatArray:
        """R·ω."""
        return np.einsum("...ij,...j->...i", quat_to_matrix(np.asarray(g, dtype=float)),
                         np.asarray(omega_local, dtype=float))

    def coords_rate(self, c: FloatArray, omega_local: FloatArray) -> FloatArray:
        """q̇ = ½ q ⊗ (ω, 0) (:func:`quat_rate`)."""
        return quat_rate(np.asarray(c, dtype=float), np.asarray(omega_local, dtype=float))

    def normalized_coords(self, c: FloatArray) -> FloatArray:
        """The quaternions over their norms, q / ‖q‖."""
        c = np.asarray(c, dtype=float)
        if c.ndim == 1:
            return c / np.linalg.norm(c)
        return c / np.linalg.norm(c, axis=-1, keepdims=True)

    def from_interface(self, attitude: FloatArray) -> FloatArray:
        """Quaternion of ZYX Euler [yaw, pitch, roll] (R = Rz·Ry·Rx)."""
        return zyx_to_quat(np.asarray(attitude, dtype=float).reshape(3))

    def to_interface(self, g: FloatArray) -> list[float]:
        """ZYX Euler [yaw, pitch, roll] of a quaternion."""
        return [float(x) for x in quat_to_zyx(np.asarray(g, dtype=float))]

    def interface_values(self, g: FloatArray) -> FloatArray:
        """ZYX Euler [yaw, pitch, roll] (…, 3) of quaternions."""
        return quat_to_zyx(np.asarray(g, dtype=float))

    def csv_columns(self) -> list[str]:
        """``base_qx, base_qy, base_qz, base_qw``."""
        return ["base_qx", "base_qy", "base_qz", "base_qw"]

    def csv_values(self, g: FloatArray) -> FloatArray:
        """Quaternions per sample (N, 4)."""
        return np.asarray(g, dtype=float).reshape(-1, 4)
