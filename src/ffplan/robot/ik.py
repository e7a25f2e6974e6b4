"""Free-floating inverse kinematics of the goal (section 4: θ from r_ee and Θ_s).

With zero momentum the system CoM stays where it started, so at the goal base attitude R_s the
base sits at r_s = r_CM − R_s·c(θ) (eq. 18) and the end effector at
r_ee = r_CM + R_s·(p_ee(θ) − c(θ)), with p_ee and c the end-effector and CoM positions in the
satellite frame. Damped least squares on that map's Jacobian (Pinocchio frame and CoM
Jacobians), from several seeds, projected onto the joint limits.

Choice among solutions (documented rule): the valid (within limits, collision-free when a
checker is given) solution closest to the start joints in ‖Δθ‖. For the paper's planar scenario
this is θ(t_f) = [0.137, −1.521] (same elbow sense as the start); for a redundant arm it picks
the member of the self-motion family reached from the start pose.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.errors import UnreachableGoalError
from ffplan.robot.chaser import ChaserModel

_LAST_DATA: list[tuple[pin.Model, pin.Data]] = []


def _data(chaser: ChaserModel) -> pin.Data:
    """A Pinocchio Data of the chaser's model, kept for the last model used.

    IK calls this hundreds of times per goal; one entry, so no model is kept alive for long.
    """
    if not _LAST_DATA or _LAST_DATA[0][0] is not chaser.model:
        _LAST_DATA[:] = [(chaser.model, chaser.model.createData())]
    return _LAST_DATA[0][1]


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
    data = _data(chaser)
    q = chaser.neutral_q(theta)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    com = np.array(pin.centerOfMass(model, data, q))
    J_com = np.array(pin.jacobianCenterOfMass(model, data, q, False))
    fid = chaser.ee_frame_id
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
        rows += list(range(6))[kind.angular_momentum_rows]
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


def solve_goal_joints(
    chaser: ChaserModel,
    target_position: FloatArray,
    R_base: FloatArray,
    r_cm: FloatArray,
    start_joints: FloatArray,
    *,
    target_rotation: FloatArray | None = None,
    is_free: Callable[[FloatArray], bool] | None = None,
    n_seeds: int = 24,
    seed: int = 0,
    tol: float = 1e-10,
    iterations: int = 200,
    all_branches: bool = False,
) -> Any:
    """Joints that put the end effector at the goal with the base at R_base (eq. 18).

    Args:
        chaser: the system.
        target_position: goal end-effector position in CS_ine (3,), m.
        R_base: goal base rotation.
        r_cm: fixed system CoM (3,).
        start_joints: the start joints (first seed, and the tie-break reference).
        target_rotation: goal end-effector rotation (optional).
        is_free: collision test of a joint vector at the goal attitude.
        n_seeds: random seeds in addition to the start joints.
        seed: seed of the generator for the random seeds.
        tol: residual (m, rad) accepted as a solution.
        iterations: DLS iterations per seed.
        all_branches: return every distinct valid solution (a list, the documented choice
            first) instead of the one nearest the start.

    Raises:
        UnreachableGoalError: no seed converges to a valid solution.
    """
    lo, hi = chaser.lower_limits, chaser.upper_limits
    rng = np.random.default_rng(seed)
    seeds = [np.asarray(start_joints, dtype=float)]
    seeds += list(rng.uniform(lo, hi, size=(n_seeds, chaser.n_joints)))
    target = np.asarray(target_position, dtype=float)
    solutions, best_residual = _converged_solutions(
        chaser, seeds, tol, lambda s: _solve_from(chaser, s, target, target_rotation, R_base,
                                                  r_cm, iterations, tol))
    if is_free is not None:
        free = [s for s in solutions if is_free(s)]
        if solutions and not free:
            raise UnreachableGoalError(
                f"every inverse-kinematics solution for the goal {_fmt(target_position)}"
                " collides"
            )
        solutions = free
    if not solutions:
        raise UnreachableGoalError(
            f"goal end effector {_fmt(target_position)} m is out of reach"
            f" at the goal attitude (best residual {best_residual:.3g} within joint limits)"
        )
    branches = goal_joint_branches(solutions, start_joints)
    return branches if all_branches else branches[0]


def _converged_solutions(
    chaser: ChaserModel,
    seeds: list[FloatArray],
    tol: float,
    solve: Callable[[FloatArray], tuple[FloatArray, float]],
) -> tuple[list[FloatArray], float]:
    """Solutions from every seed within the joint limits, and the smallest residual reached.

    ``solve(seed)`` gives (joints, residual); the solutions are turned by whole turns nearest
    the first seed (the start joints).
    """
    lo, hi = chaser.lower_limits, chaser.upper_limits
    solutions: list[FloatArray] = []
    best_residual = np.inf
    for s in seeds:
        theta, res = solve(s)
        best_residual = min(best_residual, res)
        theta = _nearest_turn(theta, seeds[0], lo, hi)
        if res < tol and np.all(theta > lo) and np.all(theta < hi):
            solutions.append(theta)
    return solutions, best_residual


def goal_joint_branches(solutions: list[FloatArray], start_joints: FloatArray,
                        min_separation_rad: float = 0.2) -> list[FloatArray]:
    """Distinct inverse-kinematics solutions, nearest to the start joints first.

    Solutions closer than ``min_separation_rad`` (∞-norm) to an earlier one count as the same
    branch; the first is the documented choice of :func:`solve_goal_joints`.
    """
    order = np.argsort([float(np.linalg.norm(s - start_joints)) for s in solutions])
    out: list[FloatArray] = []
    for i in order:
        if all(np.max(np.abs(solutions[i] - b)) > min_separation_rad for b in out):
            out.append(solutions[i])
    return out


def _nearest_turn(theta: FloatArray, ref: FloatArray, lo: FloatArray, hi: FloatArray
                  ) -> FloatArray:
    """Shift joints by whole turns (same pose) to the value nearest ``ref`` within limits."""
    out = theta.copy()
    turn = 2.0 * np.pi
    for i in range(out.size):
        k = np.round((ref[i] - out[i]) / turn)
        for cand in (out[i] + k * turn, out[i] + (k - 1) * turn, out[i] + (k + 1) * turn):
            if lo[i] < cand < hi[i] and abs(cand - ref[i]) < abs(out[i] - ref[i]):
                out[i] = cand
    return out


def _fmt(x: FloatArray) -> str:
    return "[" + ", ".join(f"{float(v):.4g}" for v in np.asarray(x).reshape(-1)) + "]"
