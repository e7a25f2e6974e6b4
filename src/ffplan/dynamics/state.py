"""The free-floating state and its zero-momentum reduction (eq. 1–3, 18–20).

Conventions. Pinocchio's configuration of the root joint is the pose of the satellite frame
CS_s (origin at the satellite's reference point: the root link origin, which the bundled models
put at the satellite CoM); its velocity is expressed in CS_s. The paper's state
x = [v_s, ω_s, θ̇, r_s, Θ_s, θ] (eq. 2–3) is inertial; :class:`FullState` converts. The reduced
RRT state x_RRT = [ω_s, θ̇, Θ_s, θ] (eq. 20) leaves out r_s and v_s: the system CoM is fixed
(eq. 18) and the linear momentum is zero (eq. 19).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.bases.rotations import quat_to_matrix, quat_to_zyx, yaw_to_matrix, zyx_to_quat
from ffplan.robot.chaser import ChaserModel

#: rows of the centroidal momentum [linear xyz, angular xyz] a planar root can change
_PLANAR_ROWS = [0, 1, 5]


def attitude_to_quat(chaser: ChaserModel, attitude: FloatArray) -> FloatArray:
    """Interface attitude (planar [ψ] or ZYX Euler) to the root joint's rotation coordinates.

    Returns [cos ψ, sin ψ] for a planar root and a quaternion (x, y, z, w) for a free-flyer.
    """
    att = np.asarray(attitude, dtype=float).reshape(-1)
    if chaser.base == "planar":
        return np.array([np.cos(att[0]), np.sin(att[0])])
    return zyx_to_quat(att)


def rotation_of(chaser: ChaserModel, attitude_coords: FloatArray) -> FloatArray:
    """Rotation matrices of attitude coordinates: planar yaw (…,) or quaternions (…, 4)."""
    if chaser.base == "planar":
        return yaw_to_matrix(np.asarray(attitude_coords))
    return quat_to_matrix(np.asarray(attitude_coords))


def com_in_base(chaser: ChaserModel, theta: FloatArray) -> FloatArray:
    """Centre of mass of the system in the satellite frame CS_s (m)."""
    data = chaser.model.createData()
    return np.array(pin.centerOfMass(chaser.model, data, chaser.neutral_q(theta)))


def base_position(
    chaser: ChaserModel, theta: FloatArray, R_base: FloatArray, r_cm: FloatArray
) -> FloatArray:
    """Position of the satellite frame for a fixed system CoM ``r_cm`` (eq. 18), shape (3,)."""
    return np.asarray(r_cm) - R_base @ com_in_base(chaser, theta)


def configuration(
    chaser: ChaserModel, theta: FloatArray, attitude_coords: FloatArray, r_cm: FloatArray
) -> FloatArray:
    """Pinocchio q with the base placed by eq. 18.

    Args:
        chaser: the system.
        theta: joint positions (n,).
        attitude_coords: planar yaw ψ (scalar or (1,)) or quaternion (4,).
        r_cm: fixed system CoM in CS_ine (3,).
    """
    q = chaser.neutral_q(theta)
    att = np.asarray(attitude_coords, dtype=float).reshape(-1)
    if chaser.base == "planar":
        R = yaw_to_matrix(att[0])
        q[2:4] = [np.cos(att[0]), np.sin(att[0])]
        q[0:2] = base_position(chaser, theta, R, r_cm)[:2]
    else:
        R = quat_to_matrix(att)
        q[3:7] = att
        q[0:3] = base_position(chaser, theta, R, r_cm)
    return q


def zero_momentum_base_velocity(
    chaser: ChaserModel, theta: FloatArray, dtheta: FloatArray
) -> FloatArray:
    """Base velocity (in CS_s) that makes the total linear and angular momentum zero.

    Solves A_g,base · v_base = −A_g,joints · θ̇ with the centroidal momentum matrix
    (``pin.computeCentroidalMap``); with the base at the origin the momentum is expressed in
    CS_s, so the result is independent of the base pose. Gives v_s of eq. 19 and the ω_s of
    zero angular momentum.

    Returns:
        v_base of length 3 (planar: vx, vy, ω) or 6 (free-flyer: v, ω).
    """
    data = chaser.model.createData()
    A = np.array(pin.computeCentroidalMap(chaser.model, data, chaser.neutral_q(theta)))
    nvb = chaser.nv_base
    if chaser.base == "planar":
        A = A[_PLANAR_ROWS]
    return -np.linalg.solve(A[:, :nvb], A[:, nvb:] @ np.asarray(dtheta, dtype=float))


def momentum_map(chaser: ChaserModel, theta: FloatArray) -> FloatArray:
    """−A_base⁻¹·A_joints: maps θ̇ to the zero-momentum base velocity (in CS_s)."""
    data = chaser.model.createData()
    A = np.array(pin.computeCentroidalMap(chaser.model, data, chaser.neutral_q(theta)))
    nvb = chaser.nv_base
    if chaser.base == "planar":
        A = A[_PLANAR_ROWS]
    return -np.linalg.solve(A[:, :nvb], A[:, nvb:])


def momentum_world(chaser: ChaserModel, q: FloatArray, v: FloatArray) -> FloatArray:
    """Total momentum [linear, angular about the system CoM] in CS_ine (6,)."""
    data = chaser.model.createData()
    h = pin.computeCentroidalMomentum(chaser.model, data, q, v)
    return np.concatenate([np.array(h.linear), np.array(h.angular)])


@dataclass(frozen=True)
class FullState:
    """The paper's state x = [q_v, q_p] (eq. 1–3) with inertial velocities.

    Attributes:
        v_s: satellite linear velocity in CS_ine (m/s), shape (2,) planar or (3,).
        omega_s: satellite angular velocity in CS_ine (rad/s), shape (1,) or (3,).
        dtheta: joint velocities (rad/s).
        r_s: satellite position in CS_ine (m).
        attitude: Θ_s: planar [ψ] or ZYX Euler [yaw, pitch, roll] (rad).
        theta: joint positions (rad).
    """

    v_s: FloatArray
    omega_s: FloatArray
    dtheta: FloatArray
    r_s: FloatArray
    attitude: FloatArray
    theta: FloatArray

    def vector(self) -> FloatArray:
        """X as one vector [v_s, ω_s, θ̇, r_s, Θ_s, θ]."""
        parts = (self.v_s, self.omega_s, self.dtheta, self.r_s, self.attitude, self.theta)
        return np.concatenate([np.atleast_1d(p) for p in parts])

    def reduced(self) -> FloatArray:
        """x_RRT = [ω_s, θ̇, Θ_s, θ] (eq. 20)."""
        parts = (self.omega_s, self.dtheta, self.attitude, self.theta)
        return np.concatenate([np.atleast_1d(p) for p in parts])

    @classmethod
    def from_pinocchio(cls, chaser: ChaserModel, q: FloatArray, v: FloatArray) -> FullState:
        """Convert Pinocchio (q, v) (base velocity in CS_s) to the inertial state."""
        n = chaser.n_joints
        if chaser.base == "planar":
            psi = float(np.arctan2(q[3], q[2]))
            R = yaw_to_matrix(np.asarray(psi))[:2, :2]
            return cls(R @ v[0:2], np.array([v[2]]), v[3:].copy(), q[0:2].copy(),
                       np.array([psi]), q[4:].copy())
        R = quat_to_matrix(q[3:7])
        return cls(R @ v[0:3], R @ v[3:6], v[6:].copy(), q[0:3].copy(),
                   quat_to_zyx(q[3:7]), q[7 : 7 + n].copy())

    def to_pinocchio(self, chaser: ChaserModel) -> tuple[FloatArray, FloatArray]:
        """Convert to Pinocchio (q, v) with the base velocity in CS_s."""
        q = chaser.neutral_q(self.theta)
        v = np.zeros(chaser.model.nv)
        v[chaser.nv_base :] = self.dtheta
        if chaser.base == "planar":
            psi = float(self.attitude[0])
            R = yaw_to_matrix(np.asarray(psi))[:2, :2]
            q[0:2], q[2:4] = self.r_s, [np.cos(psi), np.sin(psi)]
            v[0:2], v[2] = R.T @ self.v_s, self.omega_s[0]
        else:
            quat = zyx_to_quat(self.attitude)
            R = quat_to_matrix(quat)
            q[0:3], q[3:7] = self.r_s, quat
            v[0:3], v[3:6] = R.T @ self.v_s, R.T @ self.omega_s
        return q, v

    @classmethod
    def from_reduced(
        cls,
        chaser: ChaserModel,
        omega_s: FloatArray,
        dtheta: FloatArray,
        attitude: FloatArray,
        theta: FloatArray,
        r_cm: FloatArray,
    ) -> FullState:
        """Rebuild x from x_RRT.

        r_s follows from the fixed CoM (eq. 18), v_s from zero linear momentum (eq. 19).
        """
        att = np.asarray(attitude, dtype=float).reshape(-1)
        coords = att[0] if chaser.base == "planar" else zyx_to_quat(att)
        R = rotation_of(chaser, coords)
        theta = np.asarray(theta, dtype=float)
        dtheta = np.asarray(dtheta, dtype=float)
        r_s = base_position(chaser, theta, R, r_cm)
        omega = np.atleast_1d(np.asarray(omega_s, dtype=float))
        # eq. 19: v_s = −(1/m_s)·Σ m_i v_i, i.e. the CoM velocity is zero
        data = chaser.model.createData()
        q = chaser.neutral_q(theta)
        v = np.zeros(chaser.model.nv)
        v[chaser.nv_base :] = dtheta
        if chaser.base == "planar":
            v[2] = omega[0]
        else:
            v[3:6] = R.T @ omega
        pin.centerOfMass(chaser.model, data, q, v)
        v_s_local = -np.array(data.vcom[0])  # base frame; base linear velocity was zero
        v_s = (R @ v_s_local)[: 2 if chaser.base == "planar" else 3]
        dim = 2 if chaser.base == "planar" else 3
        return cls(v_s, omega, dtheta, r_s[:dim], att, theta)

    @classmethod
    def at_rest_or_moving(
        cls,
        chaser: ChaserModel,
        attitude: FloatArray,
        theta: FloatArray,
        dtheta: FloatArray,
        r_cm: FloatArray,
    ) -> FullState:
        """The zero-momentum state with attitude Θ_s, joints θ and joint rates θ̇."""
        vb = zero_momentum_base_velocity(chaser, theta, dtheta)
        att = np.asarray(attitude, dtype=float).reshape(-1)
        if chaser.base == "planar":
            omega = np.array([vb[2]])
        else:
            omega = quat_to_matrix(zyx_to_quat(att)) @ vb[3:6]
        return cls.from_reduced(chaser, omega, dtheta, att, theta, r_cm)
