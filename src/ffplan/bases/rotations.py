"""Rotation arithmetic: ZYX Euler angles at the interface, quaternions inside, geodesics.

Quaternions are stored (x, y, z, w) as in Pinocchio and scipy. Planar attitudes are a single
yaw angle ψ (rad), kept unwrapped so that a trajectory's attitude is continuous. scipy's
``Rotation`` is imported where it is used: the kinds load with numpy alone (``ffplan --help``
lists them without loading scipy).
"""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray


def wrap_angle(angle: FloatArray | float) -> FloatArray:
    """Map angles to (-π, π]."""
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def zyx_to_quat(zyx: FloatArray) -> FloatArray:
    """ZYX Euler [yaw, pitch, roll] (rad; R = Rz(yaw)·Ry(pitch)·Rx(roll)) to quaternions."""
    from scipy.spatial.transform import Rotation

    return np.asarray(Rotation.from_euler("ZYX", np.asarray(zyx, dtype=float)).as_quat())


def quat_to_zyx(quat: FloatArray) -> FloatArray:
    """Quaternions (x, y, z, w) to ZYX Euler [yaw, pitch, roll] (rad)."""
    from scipy.spatial.transform import Rotation

    with np.errstate(all="ignore"):
        return np.asarray(Rotation.from_quat(np.asarray(quat, dtype=float)).as_euler("ZYX"))


def quat_to_matrix(quat: FloatArray) -> FloatArray:
    """Quaternions (…, 4) to rotation matrices (…, 3, 3)."""
    q = np.asarray(quat, dtype=float)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - z * w)
    R[..., 0, 2] = 2 * (x * z + y * w)
    R[..., 1, 0] = 2 * (x * y + z * w)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - x * w)
    R[..., 2, 0] = 2 * (x * z - y * w)
    R[..., 2, 1] = 2 * (y * z + x * w)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def yaw_to_matrix(yaw: FloatArray) -> FloatArray:
    """Planar yaw angles (…) to rotation matrices about z (…, 3, 3)."""
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.zeros(np.shape(yaw) + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1] = c, -s, s, c
    R[..., 2, 2] = 1.0
    return R


def quat_geodesic(qa: FloatArray, qb: FloatArray) -> FloatArray:
    """Geodesic angle between rotations (rad, in [0, π]): 2·acos(|⟨qa, qb⟩|).

    Computed as 4·atan2(‖qa − s·qb‖, ‖qa + s·qb‖) with s = sign⟨qa, qb⟩, which is the same
    angle for unit quaternions but accurate to rounding near zero (acos of a dot product one
    ulp below 1 is already 1.5e-8 rad).
    """
    qa, qb = np.asarray(qa, dtype=float), np.asarray(qb, dtype=float)
    s = np.where(np.sum(qa * qb, axis=-1) < 0.0, -1.0, 1.0)[..., None]
    diff = np.linalg.norm(qa - s * qb, axis=-1)
    plus = np.linalg.norm(qa + s * qb, axis=-1)
    return 4.0 * np.arctan2(diff, plus)


def quat_multiply(a: FloatArray, b: FloatArray) -> FloatArray:
    """Hamilton product a ⊗ b of (…, 4) quaternions (x, y, z, w)."""
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def quat_rate(quat: FloatArray, omega_local: FloatArray) -> FloatArray:
    """Time derivative of q for a body angular velocity ω in the body frame: ½ q ⊗ (ω, 0)."""
    w = np.concatenate([omega_local, np.zeros(omega_local.shape[:-1] + (1,))], axis=-1)
    return 0.5 * quat_multiply(quat, w)


def sample_rotations_in_ball(
    rng: np.random.Generator, center: FloatArray, radius_rad: float, count: int
) -> FloatArray:
    """Rotations uniform (Haar measure) within a geodesic ball around ``center``.

    The Haar measure is bi-invariant, so a uniform rotation within angle r of ``center`` is
    ``center`` ⊗ (a rotation by ω about a uniform axis), where ω on [0, r] has the density of
    the rotation angle under Haar, ∝ 1 − cos ω = 2 sin²(ω/2) (drawn by rejection against
    sin²(r/2), which accepts at least 1/3 of the draws for any r ≤ π). For r ≥ π this is the
    uniform distribution on all rotations.

    Args:
        rng: random generator.
        center: quaternion (4,) of the ball's centre.
        radius_rad: geodesic radius (rad).
        count: number of samples.
    """
    r = min(float(radius_rad), np.pi)
    omega = np.empty(0)
    while omega.size < count:
        need = count - omega.size
        w = rng.uniform(0.0, r, size=2 * need + 8)
        keep = rng.uniform(0.0, 1.0, size=w.size) * np.sin(r / 2) ** 2 <= np.sin(w / 2) ** 2
        omega = np.concatenate([omega, w[keep]])
    omega = omega[:count]
    axis = rng.normal(size=(count, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    local = np.concatenate([axis * np.sin(omega / 2)[:, None], np.cos(omega / 2)[:, None]], axis=1)
    out = quat_multiply(np.broadcast_to(np.asarray(center, dtype=float), local.shape), local)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def inverse_right_jacobian(phi: FloatArray) -> FloatArray:
    """J_r⁻¹ (3, 3) of SO(3) at the rotation vector φ (rad): log(R·exp(δ)) ≈ φ + J_r⁻¹(φ)·δ."""
    a = float(np.linalg.norm(phi))
    S = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    coef = 1.0 / 12.0 if a < 1e-6 else 1.0 / a**2 - (1.0 + np.cos(a)) / (2.0 * a * np.sin(a))
    return np.eye(3) + 0.5 * S + coef * (S @ S)


def _omega_matrix(w: FloatArray) -> FloatArray:
    """Ω(w) with q ⊗ (w, 0) = Ω(w)·q for quaternions (x, y, z, w)."""
    x, y, z = w[..., 0], w[..., 1], w[..., 2]
    Om = np.zeros(w.shape[:-1] + (4, 4))
    Om[..., 0, 1], Om[..., 0, 2], Om[..., 0, 3] = z, -y, x
    Om[..., 1, 0], Om[..., 1, 2], Om[..., 1, 3] = -z, x, y
    Om[..., 2, 0], Om[..., 2, 1], Om[..., 2, 3] = y, -x, z
    Om[..., 3, 0], Om[..., 3, 1], Om[..., 3, 2] = -x, -y, -z
    return Om


def quat_rk4_steps(w0: FloatArray, wh: FloatArray, w1: FloatArray) -> FloatArray:
    """4×4 matrices of one RK4 step of q̇ = ½ q ⊗ (ω, 0) per segment, shape (..., 4, 4).

    Args:
        w0: body rotation increments ω·Δs (..., 3) at the segments' starts, rad.
        wh: the same at their middles.
        w1: the same at their ends.
    """
    eye = np.eye(4)
    K1 = 0.5 * _omega_matrix(w0)
    Kh = 0.5 * _omega_matrix(wh)
    K2 = Kh @ (eye + 0.5 * K1)
    K3 = Kh @ (eye + 0.5 * K2)
    K4 = 0.5 * _omega_matrix(w1) @ (eye + K3)
    return eye + (K1 + 2.0 * K2 + 2.0 * K3 + K4) / 6.0
