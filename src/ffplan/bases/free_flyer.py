"""The free-flying base: SO(3), unit quaternions (x, y, z, w) inside, ZYX Euler outside."""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray
from ffplan.bases.io import FreeFlyerIO
from ffplan.bases.kind import BaseKind
from ffplan.bases.layout import FreeFlyerLayout
from ffplan.bases.policy import FREE_FLYER_POLICY
from ffplan.bases.rotations import (
    inverse_right_jacobian,
    quat_geodesic,
    quat_multiply,
    quat_rate,
    quat_rk4_steps,
    quat_to_matrix,
    sample_rotations_in_ball,
)


class FreeFlyerBase(BaseKind):
    """SO(3): a free-flying satellite, its attitude a unit quaternion (x, y, z, w)."""

    name = "free-flyer"
    n_coords = 4
    tangent_dim = 3
    workspace_dim = 3
    embed_size = 9
    embed_kind = "rotation"
    rotation_axes = slice(0, 3)
    turn_axis = None

    def __init__(self) -> None:
        self.layout = FreeFlyerLayout(self)
        self.io = FreeFlyerIO()
        self.policy = FREE_FLYER_POLICY

    def element(self, c: FloatArray) -> FloatArray:
        """The quaternion itself."""
        return np.asarray(c, dtype=float)

    def coords(self, g: FloatArray | float) -> FloatArray:
        """The quaternion itself."""
        return np.asarray(g, dtype=float)

    def identity(self) -> FloatArray:
        """(0, 0, 0, 1)."""
        return np.array([0.0, 0.0, 0.0, 1.0])

    def compose(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """The Hamilton product a ⊗ b."""
        return quat_multiply(np.asarray(a, dtype=float), np.asarray(b, dtype=float))

    def inverse(self, g: FloatArray) -> FloatArray:
        """The conjugate (−x, −y, −z, w) of unit quaternions."""
        return np.asarray(g, dtype=float) * np.array([-1.0, -1.0, -1.0, 1.0])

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

    def rk4_step(self, g: FloatArray, w0: FloatArray, wh: FloatArray, w1: FloatArray
                 ) -> FloatArray:
        """A·q per segment (:func:`quat_rk4_steps`), renormalised."""
        q = np.einsum("bij,bj->bi", quat_rk4_steps(w0, wh, w1), g)
        return q / np.linalg.norm(q, axis=1, keepdims=True)

    def rk4_along(self, g0: FloatArray | float, w0: FloatArray, wh: FloatArray,
                  w1: FloatArray) -> FloatArray:
        """The steps in time order, each renormalised (N, 4)."""
        A = quat_rk4_steps(w0, wh, w1)
        out = np.empty((A.shape[0] + 1, 4))
        q = np.asarray(g0, dtype=float).reshape(4)
        out[0] = q
        for k in range(A.shape[0]):
            q = A[k] @ q
            q = q / np.sqrt(q @ q)
            out[k + 1] = q
        return out

    def rk4_end(self, g0: FloatArray | float, w0: FloatArray, wh: FloatArray,
                w1: FloatArray) -> FloatArray:
        """The product of each path's steps in time order, pairwise, applied to q0 (P, 4)."""
        A = quat_rk4_steps(w0, wh, w1)  # (P, N-1, 4, 4)
        while A.shape[1] > 1:
            odd = A[:, -1:] if A.shape[1] % 2 else None
            A = A[:, 1::2] @ A[:, 0 : A.shape[1] - (A.shape[1] % 2) : 2]
            if odd is not None:
                A = np.concatenate([A, odd], axis=1)
        q = A[:, 0] @ np.asarray(g0, dtype=float).reshape(4)
        return q / np.linalg.norm(q, axis=-1, keepdims=True)
