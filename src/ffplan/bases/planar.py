"""The planar base: a satellite turning about z, SO(2) with an unwrapped yaw ψ."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ffplan._types import FloatArray
from ffplan.bases.kind import BaseKind
from ffplan.bases.rotations import yaw_to_matrix

_TWO_PI = 2.0 * np.pi

if TYPE_CHECKING:  # Pinocchio is imported where it is used (a fast ``ffplan --help``)
    import pinocchio as pin


class PlanarBase(BaseKind):
    """Pinocchio's planar root: q = [x, y, cos ψ, sin ψ, θ…], v = [vx, vy, ω, θ̇…] (base frame)."""

    name = "planar"
    nq = 4
    nv = 3
    n_coords = 1
    n_interface = 1
    tangent_dim = 1
    workspace_dim = 2
    embed_size = 2
    embed_kind = "circle"
    momentum_rows = [0, 1, 5]
    omega_rows = slice(2, 3)
    self_collision_default = False
    kernel_code = True
    angular_momentum_rows = slice(5, 6)
    rotation_axes = slice(2, 3)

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

    def element(self, c: FloatArray) -> FloatArray:
        """ψ of (…, 1) coordinates."""
        return np.asarray(c, dtype=float)[..., 0]

    def coords(self, g: FloatArray | float) -> FloatArray:
        """(…, 1) coordinates of ψ."""
        return np.asarray(g, dtype=float)[..., None]

    def identity(self) -> FloatArray:
        """ψ = 0."""
        return np.asarray(0.0)

    def matrix(self, g: FloatArray) -> FloatArray:
        """Rotations about z."""
        return yaw_to_matrix(np.asarray(g, dtype=float))

    def exp(self, xi: FloatArray) -> FloatArray:
        """ψ = ξ."""
        return np.asarray(xi, dtype=float)[..., 0]

    def log(self, g: FloatArray) -> FloatArray:
        """ξ = ψ (unwrapped: the turn itself, not its class mod 2π)."""
        return np.asarray(g, dtype=float)[..., None]

    def residual(self, g: FloatArray, goal: FloatArray) -> FloatArray:
        """[ψ − ψ_goal] (unwrapped)."""
        return np.array([float(np.asarray(g).reshape(-1)[0]) - float(np.asarray(goal)
                                                                       .reshape(-1)[0])])

    def distance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Wrapped |Δψ| (rad, in [0, π])."""
        delta = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
        return np.abs(delta - _TWO_PI * np.round(delta / _TWO_PI))

    def error_deg(self, g: FloatArray, goal: FloatArray) -> float:
        """|ψ − ψ_goal| in degrees, unwrapped (eq. 27; a full extra turn is an error)."""
        return float(np.rad2deg(abs(float(np.asarray(g).reshape(-1)[0])
                                    - float(np.asarray(goal).reshape(-1)[0]))))

    def unwrap_near(self, g: FloatArray, reference: FloatArray) -> FloatArray:
        """ψ + 2πk closest to the reference yaw."""
        g = np.asarray(g, dtype=float)
        return g + _TWO_PI * np.round((np.asarray(reference, dtype=float) - g) / _TWO_PI)

    def midpoint(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """The mean yaw."""
        return np.asarray(0.5 * (float(np.asarray(a).reshape(-1)[0])
                                 + float(np.asarray(b).reshape(-1)[0])))

    def interpolate(self, a: FloatArray, b: FloatArray, t: float) -> FloatArray:
        """The straight line ψ = a + t·(b − a)."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        return a + t * (b - a)

    def rotate_tangent(self, R: FloatArray, v: FloatArray) -> FloatArray:
        """ω_z is the same in every frame that shares z."""
        return np.asarray(v, dtype=float)

    def tangent_cross(self, xi: FloatArray, p: FloatArray) -> FloatArray:
        """ξ·(z × p)."""
        xi, p = np.asarray(xi, dtype=float), np.asarray(p, dtype=float)
        zx = np.stack([-p[:, 1], p[:, 0], np.zeros(p.shape[0])], axis=1)
        return zx.reshape(zx.shape + (1,) * (xi.ndim - 2)) * xi[:, 0][:, None]

    def residual_variation(self, r: FloatArray, R: FloatArray, xi: FloatArray) -> FloatArray:
        """The yaw changes by ξ itself."""
        return np.asarray(xi, dtype=float)

    def sample_ball(self, rng: np.random.Generator, center: FloatArray, radius_rad: float,
                    count: int) -> FloatArray:
        """ψ uniform in [center − r, center + r] (count,)."""
        return float(np.asarray(center).reshape(-1)[0]) + rng.uniform(-1.0, 1.0, count) * \
            radius_rad

    def embed(self, g: FloatArray) -> FloatArray:
        """(cos ψ, sin ψ): chord 2·sin(Δ/2) ≤ Δ."""
        psi = np.asarray(g, dtype=float)
        return np.stack([np.cos(psi), np.sin(psi)], axis=-1)

    def omega_world(self, g: FloatArray, omega_local: FloatArray) -> FloatArray:
        """ω_z is the same in every frame that shares z."""
        return np.asarray(omega_local, dtype=float)

    def coords_rate(self, c: FloatArray, omega_local: FloatArray) -> FloatArray:
        """ψ̇ = ω_z."""
        return np.asarray(omega_local, dtype=float)

    def normalized_coords(self, c: FloatArray) -> FloatArray:
        """Any yaw is on the group: ψ as it is."""
        return np.asarray(c, dtype=float)

    def from_interface(self, attitude: FloatArray) -> FloatArray:
        """ψ of [ψ]."""
        return np.asarray(float(np.asarray(attitude, dtype=float).reshape(-1)[0]))

    def to_interface(self, g: FloatArray) -> list[float]:
        """[ψ]."""
        return [float(np.asarray(g).reshape(-1)[0])]

    def goal_interface(self, goal: FloatArray, start: FloatArray) -> FloatArray:
        """The goal yaw as the turn nearest the start's (|ψ_goal − ψ_start| ≤ π)."""
        psi0 = float(np.asarray(start).reshape(-1)[0])
        return np.array([psi0 + math.remainder(float(np.asarray(goal).reshape(-1)[0]) - psi0,
                                               _TWO_PI)])

    def interface_values(self, g: FloatArray) -> FloatArray:
        """ψ (…, 1)."""
        return np.asarray(g, dtype=float)[..., None]

    def csv_columns(self) -> list[str]:
        """``base_yaw``."""
        return ["base_yaw"]

    def csv_values(self, g: FloatArray) -> FloatArray:
        """ψ per sample (N, 1)."""
        return np.asarray(g, dtype=float).reshape(-1, 1)
