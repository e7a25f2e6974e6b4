"""The free-floating state and its zero-momentum reduction (eq. 1–3, 18–20).

Conventions. Pinocchio's configuration of the root joint is the pose of the satellite frame
CS_s (origin at the satellite's reference point: the root link origin, which the bundled models
put at the satellite CoM); its velocity is expressed in CS_s. The paper's state
x = [v_s, ω_s, θ̇, r_s, Θ_s, θ] (eq. 2–3) is inertial. The reduced RRT state
x_RRT = [ω_s, θ̇, Θ_s, θ] (eq. 20) leaves out r_s and v_s: the system CoM is fixed (eq. 18,
:func:`configuration`) and the linear momentum is zero (eq. 19,
:func:`zero_momentum_base_velocity`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.robot.chaser import ChaserModel


def com_in_base(chaser: ChaserModel, theta: FloatArray) -> FloatArray:
    """Centre of mass of the system in the satellite frame CS_s (m)."""
    data = chaser.model.createData()
    return np.array(pin.centerOfMass(chaser.model, data, chaser.neutral_q(theta)))


def configuration(
    chaser: ChaserModel, theta: FloatArray, attitude_coords: FloatArray | float,
    r_cm: FloatArray
) -> FloatArray:
    """Pinocchio q with the base placed by eq. 18 (:meth:`BaseKind.configuration`).

    Args:
        chaser: the system.
        theta: joint positions (n,), rad.
        attitude_coords: state coordinates of the attitude: planar yaw ψ (scalar or (1,)),
            rad, or quaternion (4,).
        r_cm: fixed system CoM in CS_ine (3,), m.
    """
    kind = chaser.kind
    g = kind.element(np.asarray(attitude_coords, dtype=float).reshape(kind.n_coords))
    return kind.layout.configuration(chaser.model, theta, g, r_cm)


def _centroidal_rows(chaser: ChaserModel, theta: FloatArray) -> FloatArray:
    """Rows of the centroidal momentum matrix (at the base origin) the root can change."""
    data = chaser.model.createData()
    A = np.array(pin.computeCentroidalMap(chaser.model, data, chaser.neutral_q(theta)))
    return A[chaser.kind.layout.momentum_rows]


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
    A = _centroidal_rows(chaser, theta)
    nvb = chaser.nv_base
    return np.asarray(-np.linalg.solve(A[:, :nvb], A[:, nvb:] @ np.asarray(dtheta, dtype=float)),
                      dtype=np.float64)


def momentum_map(chaser: ChaserModel, theta: FloatArray) -> FloatArray:
    """−A_base⁻¹·A_joints: maps θ̇ to the zero-momentum base velocity (in CS_s)."""
    A = _centroidal_rows(chaser, theta)
    nvb = chaser.nv_base
    return np.asarray(-np.linalg.solve(A[:, :nvb], A[:, nvb:]), dtype=np.float64)


def momentum_world(chaser: ChaserModel, q: FloatArray, v: FloatArray) -> FloatArray:
    """Total momentum [linear, angular about the system CoM] in CS_ine (6,)."""
    data = chaser.model.createData()
    h = pin.computeCentroidalMomentum(chaser.model, data, q, v)
    return np.concatenate([np.array(h.linear), np.array(h.angular)])
