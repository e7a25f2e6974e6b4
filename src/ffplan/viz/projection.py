"""Trees projected for display: joint space, end-effector space, edges and the connecting path."""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.kinematics import BatchKinematics


def split_states(chaser: ChaserModel, states: FloatArray) -> tuple[FloatArray, FloatArray,
                                                                     FloatArray]:
    """Tree states [θ (n), v (nv), attitude] → (θ (N, n), v (N, nv), attitude elements).

    The elements are (N,) yaws or (N, 4) quaternions.
    """
    states = np.atleast_2d(states)
    n, nv = chaser.n_joints, chaser.model.nv
    return states[:, :n], states[:, n : n + nv], chaser.kind.element(states[:, n + nv :])


def end_effector_positions(chaser: ChaserModel, theta: FloatArray, att: FloatArray,
                           r_cm: FloatArray) -> FloatArray:
    """End-effector positions in CS_ine with the base placed by the fixed CoM (eq. 18).

    Args:
        chaser: the system.
        theta: (N, n) joints (rad).
        att: (N,) attitude elements: planar yaw (rad) or (N, 4) quaternions (x, y, z, w).
        r_cm: (3,) system centre of mass in CS_ine (m).

    Returns:
        (N, 3) positions (m).
    """
    theta = np.atleast_2d(theta)
    kin = BatchKinematics(chaser.model, chaser.kind)
    frame = chaser.model.frames[chaser.ee_frame_id]
    ee_b = kin.points(theta, [int(frame.parentJoint)], np.array([frame.placement.translation]))
    com_b = kin.center_of_mass(theta)
    R = chaser.kind.matrix(att)
    return np.asarray(r_cm)[None, :] + np.einsum("bij,bj->bi", R, ee_b[:, 0] - com_b)


def edge_segments(points: FloatArray, parents: IntArray) -> FloatArray:
    """(E, 2, d) segments from each non-root vertex to its parent."""
    child = np.flatnonzero(parents >= 0)
    return np.stack([points[parents[child]], points[child]], axis=1)


def path_to_root(parents: IntArray, index: int) -> IntArray:
    """Vertex indices from ``index`` back to the root (inclusive)."""
    path = [int(index)]
    while parents[path[-1]] >= 0:
        path.append(int(parents[path[-1]]))
        if len(path) > parents.size:
            raise ValueError("the parent links of the tree contain a cycle")
    return np.asarray(path, dtype=np.int64)
