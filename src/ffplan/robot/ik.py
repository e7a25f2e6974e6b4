"""Free-floating inverse kinematics of the goal (section 4: θ from r_ee and Θ_s).

With zero momentum the system CoM stays where it started, so at the goal base attitude R_s the
base sits at r_s = r_CM − R_s·c(θ) (eq. 18) and the end effector at
r_ee = r_CM + R_s·(p_ee(θ) − c(θ)), with p_ee and c the end-effector and CoM positions in the
satellite frame. Damped least squares on that map's Jacobian (Pinocchio frame and CoM
Jacobians), from the seeds of :mod:`ffplan.robot.ik_branches`, projected onto the joint limits.

Choice among solutions (documented rule, :func:`goal_branches`): the branch that keeps the
planning clearance (collision-free when only a collision checker is given) of least joint
travel ‖θ − θ_start‖, then of most clearance; on a redundant goal each branch is first slid
along its self-motion to its point nearest the start. For the paper's planar scenario this is
θ(t_f) = [0.137, −1.521] (same elbow sense as the start).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.errors import UnreachableGoalError
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.ik_branches import BranchSearch, BranchSearchOptions, search_branches

_LAST_DATA: list[tuple[pin.Model, str, pin.Data, int]] = []


def _data(chaser: ChaserModel) -> tuple[pin.Data, int]:
    """A Pinocchio Data of the chaser's model and its end-effector frame index (the last model).

    IK calls this thousands of times per goal; one entry, so no model is kept alive for long.
    """
    if (not _LAST_DATA or _LAST_DATA[0][0] is not chaser.model
            or _LAST_DATA[0][1] != chaser.end_effector_frame):
        _LAST_DATA[:] = [(chaser.model, chaser.end_effector_frame, chaser.model.createData(),
                          chaser.ee_frame_id)]
    return _LAST_DATA[0][2], _LAST_DATA[0][3]


def end_effector_pose(
    chaser: ChaserModel, theta: FloatArray, R_base: FloatArray, r_cm: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """End-effector position and rotation in CS_ine, and the 6×n Jacobian wrt θ.

    Args:
        chaser: the system.
        theta: joint positions.
        R_base: base rotation in CS_ine.
        r_cm: fixed system CoM (3,).

    Returns:
        position (3,), rotation (3, 3), Jacobian (6, n) [linear; angular] in CS_ine.
    """
    model = chaser.model
    data, fid = _data(chaser)
    q = chaser.neutral_q(theta)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    com = np.array(pin.centerOfMass(model, data, q))
    J_com = np.array(pin.jacobianCenterOfMass(model, data, q, False))
    J_ee = np.array(pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED))
    nvb = chaser.nv_base
    frame = data.oMf[fid]
    p_rel = np.array(frame.translation) - com
    position = np.asarray(r_cm) + R_base @ p_rel
    rotation = R_base @ np.array(frame.rotation)
    J = np.vstack([R_base @ (J_ee[:3, nvb:] - J_com[:, nvb:]), R_base @ J_ee[3:, nvb:]])
    return position, rotation, J


#: DLS iterations without progress after which a seed is given up
STALL_WINDOW = 10


def _task_rows(chaser: ChaserModel, with_rotation: bool) -> list[int]:
    """Rows of the [position; rotation] error the base kind can reach.

    A planar system moves in x, y and turns about z only.
    """
    kind = chaser.kind
    rows = list(range(kind.workspace_dim))
    if with_rotation:
        rows += list(range(6))[kind.layout.angular_momentum_rows]
    return rows


def _solve_from(
    chaser: ChaserModel,
    seed: FloatArray,
    target_position: FloatArray,
    target_rotation: FloatArray | None,
    R_base: FloatArray,
    r_cm: FloatArray,
    iterations: int,
    tol: float,
) -> tuple[FloatArray, float]:
    lo, hi = chaser.lower_limits, chaser.upper_limits
    keep = _task_rows(chaser, target_rotation is not None)
    theta = np.clip(seed.astype(float), lo, hi)
    damping = 1e-3
    err_norm = np.inf
    history: list[float] = []
    for _ in range(iterations):
        pos, rot, J = end_effector_pose(chaser, theta, R_base, r_cm)
        e = [target_position - pos]
        rows = [J[:3]]
        if target_rotation is not None:
            e.append(rot @ pin.log3(rot.T @ target_rotation))
            rows.append(J[3:])
        err = np.concatenate(e)
        Jm = np.vstack(rows)
        err, Jm = err[keep], Jm[keep]
        err_norm = float(np.linalg.norm(err))
        if err_norm < tol:
            break
        history.append(err_norm)
        if len(history) > STALL_WINDOW and err_norm > (1.0 - 1e-6) * history[-STALL_WINDOW - 1]:
            break  # no progress over the window: this seed ends at a limit or a local minimum
        JJt = Jm @ Jm.T + damping**2 * np.eye(Jm.shape[0])
        step = Jm.T @ np.linalg.solve(JJt, err)
        theta = np.clip(theta + step, lo, hi)
    return theta, err_norm


@dataclass(frozen=True)
class IKGoal:
    """Where the goal puts the end effector, with the base attitude and CoM it is solved at.

    Attributes:
        position: goal end-effector position in CS_ine (3,), m.
        R_base: goal base rotation in CS_ine (3, 3).
        r_cm: fixed system CoM in CS_ine (3,), m.
        rotation: goal end-effector rotation in CS_ine (3, 3); None: position only.
    """

    position: FloatArray
    R_base: FloatArray
    r_cm: FloatArray
    rotation: FloatArray | None = None


def goal_branches(
    chaser: ChaserModel,
    goal: IKGoal,
    start_joints: FloatArray,
    *,
    is_free: Callable[[FloatArray], bool] | None = None,
    keeps_clearance: Callable[[FloatArray], bool] | None = None,
    clearance: Callable[[FloatArray], float] | None = None,
    options: BranchSearchOptions | None = None,
) -> BranchSearch:
    """The goal's IK branches (eq. 18), the documented choice first (:mod:`.ik_branches`).

    Args:
        chaser: the system.
        goal: the end-effector goal, the base rotation and the system CoM.
        start_joints: the start joints (first seed, and the travel reference).
        is_free: collision test of a joint vector at the goal attitude.
        keeps_clearance: the same test with the planning clearance.
        clearance: smallest pair distance at the goal attitude (m).
        options: the search's seeds and tolerances.

    Raises:
        UnreachableGoalError: no seed converges to a collision-free solution.
    """
    target_position, target_rotation = goal.position, goal.rotation
    R_base, r_cm = goal.R_base, goal.r_cm
    target = np.asarray(target_position, dtype=float)
    keep = _task_rows(chaser, target_rotation is not None)
    opts = options or BranchSearchOptions()

    def solve(seed: FloatArray, iterations: int) -> tuple[FloatArray, float]:
        return _solve_from(chaser, seed, target, target_rotation, R_base, r_cm, iterations,
                           opts.tol)

    def task_jacobian(theta: FloatArray) -> FloatArray:
        J = end_effector_pose(chaser, theta, R_base, r_cm)[2]
        return np.asarray(J if target_rotation is not None else J[:3])[keep]

    found = search_branches(chaser, start_joints, solve, task_jacobian, is_free=is_free,
                            keeps_clearance=keeps_clearance, clearance=clearance,
                            options=opts)
    if not found.branches:
        raise UnreachableGoalError(
            f"goal end effector {_fmt(target_position)} m is out of reach"
            f" at the goal attitude (best residual {found.best_residual:.3g} within joint"
            " limits)"
        )
    if not found.branches[0].collision_free:
        raise UnreachableGoalError(
            f"every inverse-kinematics solution for the goal {_fmt(target_position)}"
            f" collides ({len(found.branches)} branches found from {found.dls_runs} seeds)"
        )
    return found


def solve_goal_joints(chaser: ChaserModel, goal: IKGoal, start_joints: FloatArray, *,
                      is_free: Callable[[FloatArray], bool] | None = None,
                      n_seeds: int = BranchSearchOptions.random_seeds, seed: int = 0
                      ) -> FloatArray:
    """Joints that put the end effector at the goal with the base at ``goal.R_base`` (eq. 18).

    The first branch of :func:`goal_branches`: the collision-free one nearest the start.

    Args:
        chaser: the system.
        goal: the end-effector goal, the base rotation and the system CoM.
        start_joints: the start joints.
        is_free: collision test of a joint vector at the goal attitude.
        n_seeds: random seeds after the structured ones.
        seed: seed of the generator for the random seeds.

    Raises:
        UnreachableGoalError: no seed converges to a valid solution.
    """
    found = goal_branches(chaser, goal, start_joints, is_free=is_free,
                          options=BranchSearchOptions(random_seeds=n_seeds, seed=seed))
    return found.branches[0].joints


def _fmt(x: FloatArray) -> str:
    return "[" + ", ".join(f"{float(v):.4g}" for v in np.asarray(x).reshape(-1)) + "]"
