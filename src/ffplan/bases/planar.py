"""The planar base: a satellite turning about z, SO(2) with an unwrapped yaw ψ."""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray
from ffplan.bases.io import PlanarIO
from ffplan.bases.kind import BaseKind
from ffplan.bases.layout import PlanarLayout
from ffplan.bases.policy import PLANAR_POLICY
from ffplan.bases.rotations import yaw_to_matrix

_TWO_PI = 2.0 * np.pi


class PlanarBase(BaseKind):
    """SO(2): a satellite turning about z, its attitude an unwrapped yaw ψ (rad)."""

    name = "planar"
    n_coords = 1
    tangent_dim = 1
    workspace_dim = 2
    embed_size = 2
    embed_kind = "circle"
    rotation_axes = slice(2, 3)
    turn_axis = 2

    def __init__(self) -> None:
        self.layout = PlanarLayout(self)
        self.io = PlanarIO()
        self.policy = PLANAR_POLICY

    def element(self, c: FloatArray) -> FloatArray:
        """ψ of (…, 1) coordinates."""
        return np.asarray(c, dtype=float)[..., 0]

    def coords(self, g: FloatArray | float) -> FloatArray:
        """(…, 1) coordinates of ψ."""
        return np.asarray(g, dtype=float)[..., None]

    def identity(self) -> FloatArray:
        """ψ = 0."""
        return np.asarray(0.0)

    def compose(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """ψ_a + ψ_b (the turns add up, unwrapped)."""
        return np.asarray(a, dtype=float) + np.asarray(b, dtype=float)

    def inverse(self, g: FloatArray) -> FloatArray:
        """−ψ."""
        return -np.asarray(g, dtype=float)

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

    def rk4_step(self, g: FloatArray, w0: FloatArray, wh: FloatArray, w1: FloatArray
                 ) -> FloatArray:
        """ψ + Simpson's rule of ω_z: rotations about one axis commute, the turns add up."""
        return np.asarray(g, dtype=float) + _simpson(w0, wh, w1)

    def rk4_along(self, g0: FloatArray | float, w0: FloatArray, wh: FloatArray,
                  w1: FloatArray) -> FloatArray:
        """ψ0 plus the running sum of the segments' turns (N,)."""
        return float(np.asarray(g0).reshape(-1)[0]) + np.concatenate(
            [[0.0], np.cumsum(_simpson(w0, wh, w1))])

    def rk4_end(self, g0: FloatArray | float, w0: FloatArray, wh: FloatArray,
                w1: FloatArray) -> FloatArray:
        """ψ0 plus the sum of each path's turns (P,)."""
        return float(np.asarray(g0).reshape(-1)[0]) + _simpson(w0, wh, w1).sum(axis=-1)


def _simpson(w0: FloatArray, wh: FloatArray, w1: FloatArray) -> FloatArray:
    """The turn (…) of each segment: Simpson's rule of its ω_z increments (…, 1)."""
    return (w0[..., 0] + 4.0 * wh[..., 0] + w1[..., 0]) / 6.0
