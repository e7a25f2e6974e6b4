"""The steering problem: constraints of a spline joint path, evaluated and linearised.

Constraints (all on the path θ(u) = θ₀ + Φ·X of :class:`SplinePath`):

* final base attitude = goal: the base kind's residual (d = its tangent_dim: 1 or 3);
* final end effector = goal (when the goal is an end-effector pose rather than joints): the
  position, and the rotation when one is given, at the goal attitude (eq. 18), as a function of
  the goal shift Δg;
* clearance ≥ a margin at the samples, for every pair the scene checks (links vs obstacles and,
  in 3D, self pairs), through coal distances (:mod:`.clearance`);
* joint limits: box constraints on the control points (exact along the whole path).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray, IntArray
from ffplan.collision.scene import CollisionScene
from ffplan.optimize.attitude import PathAttitude, attitude_variation, path_attitude
from ffplan.optimize.capture import CaptureRows
from ffplan.optimize.clearance import ClearanceModel, Proximity
from ffplan.optimize.path import Sampled, SplinePath
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.ik import end_effector_pose
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import place_along
from ffplan.task import Task


@dataclass
class Evaluation:
    """Everything the constraints need at one point X."""

    X: FloatArray
    smp: Sampled
    theta: FloatArray
    attitude: PathAttitude
    base: FloatArray
    q: FloatArray
    r_att: FloatArray
    r_ee: FloatArray
    prox: Proximity


def clearance_model(chaser: ChaserModel, scene: CollisionScene | None
                    ) -> ClearanceModel | None:
    """The clearance model of a scene, or None when it checks no pairs."""
    if scene is None or not scene.n_pairs:
        return None
    return ClearanceModel(scene, BatchKinematics(chaser.model, chaser.kind))


class SteerProblem:
    """Evaluation and linearisation of the constraints on a sample grid.

    It is the :class:`~.sqp_problem.SQPProblem` that :func:`~.sqp.solve_sqp` solves.

    Args:
        task: the chaser, its scene, the start and the goal (the goal joints are the end of
            the path; an end-effector goal lets them move by the goal shift Δg).
        path: the spline basis.
        u: path parameters of the constraint samples, increasing from 0 to 1.
        active_m: pairs closer than this at a sample become constraint rows (m).
        clearance: a :func:`clearance_model` to share between problems (its geometry copy
            and prisms are built once); made here when not given.
    """

    def __init__(self, task: Task, path: SplinePath, u: FloatArray, active_m: float = 0.05,
                 clearance: ClearanceModel | None = None) -> None:
        self.task, self.path = task, path
        self.chaser, self.scene = chaser, scene = task.chaser, task.scene
        self.clearance = clearance or clearance_model(chaser, scene)
        self.kin = self.clearance.kin if self.clearance is not None else \
            BatchKinematics(chaser.model, chaser.kind)
        self.kind = kind = chaser.kind
        self.att0 = kind.element(task.start_att)  # the start attitude element
        self.active_m = active_m
        self.R_goal = kind.matrix(kind.element(task.goal_att))
        # a capture: matched velocity at t_c (the end tangent's rows), samples at their times
        self.capture = None if task.capture is None else CaptureRows(task, self.kin, path,
                                                                     self.R_goal)
        self.set_samples(u)
        self.free_goal = task.end_effector_goal is not None
        self.att_target = np.asarray(task.goal_att, dtype=float)

    def set_attitude_target(self, att: FloatArray) -> None:
        """Aim the attitude constraint at coordinates ``att`` (continuation; the EE goal stays)."""
        self.att_target = np.asarray(att, dtype=float)

    def set_samples(self, u: FloatArray) -> None:
        """Use the constraint samples u (the basis is re-evaluated there)."""
        self.u = np.asarray(u, dtype=float)
        #: the samples' times (s) when the timing is fixed (a capture), else None
        self.times = None if self.capture is None else self.capture.timing.time(self.u)
        self.smp = self.path.sample(self.u)
        self.smp_mid = self.path.sample(0.5 * (self.u[1:] + self.u[:-1]))

    @property
    def lower_limits(self) -> FloatArray:
        """(n,) lower joint limits: the bound of every control point (rad or m)."""
        return self.chaser.lower_limits

    @property
    def upper_limits(self) -> FloatArray:
        """(n,) upper joint limits (rad or m)."""
        return self.chaser.upper_limits

    @property
    def goal_joints(self) -> FloatArray:
        """(n,) the goal joints that the goal shift (the last row of X) moves."""
        return self.task.goal_joints

    @property
    def d_att(self) -> int:
        """Dimension of the attitude residual."""
        return self.kind.tangent_dim

    def evaluate(self, X: FloatArray, *, proximity: bool = True) -> Evaluation:
        """The path, its attitudes and placements, the residuals and the close pairs at X."""
        theta = self.smp.theta(X)
        pa = path_attitude(self.kind, self.kin, theta, self.att0)
        placed = place_along(self.chaser, self.kin, theta, pa.att, self.task.r_cm)
        r_att = self.attitude_residual(pa.att[-1])
        r_ee = self.ee_residual(X)
        if proximity and self.clearance is not None:
            frames = self._body_frames(theta, pa.R, placed.base_position)
            prox = self.clearance.proximity(placed.q, self.active_m, frames) \
                if self.times is None else \
                self.clearance.proximity(placed.q, self.active_m, frames, self.times)
        else:
            prox = _no_proximity(theta.shape[0])
        return Evaluation(X, self.smp, theta, pa, placed.base_position, placed.q, r_att, r_ee,
                          prox)

    def _body_frames(self, theta: FloatArray, R: FloatArray, base: FloatArray
                     ) -> tuple[FloatArray, FloatArray]:
        """World placements (N, nb, 3, 3), (N, nb, 3) of the bodies (0 = base) at the samples."""
        Rj, pj = self.kin.joint_frames(theta)
        return (np.einsum("nab,njbc->njac", R, Rj),
                base[:, None, :] + np.einsum("nab,njb->nja", R, pj))

    def attitude_residual(self, att: FloatArray) -> FloatArray:
        """Residual (d,) of a final attitude element against the attitude target."""
        return self.kind.residual(att, self.kind.element(self.att_target))

    def ee_residual(self, X: FloatArray) -> FloatArray:
        """End-effector residual at the goal joints + Δg with the base at the goal attitude."""
        if not self.free_goal:
            return np.zeros(0)
        pose = self._ee(self.task.goal_joints + X[-1])[0]
        return pose if self.capture is None else np.concatenate([pose,
                                                                 self.capture.residual(X)])

    def _ee(self, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        task, goal = self.task, self.task.end_effector_goal
        assert goal is not None
        pos, rot, J = end_effector_pose(self.chaser, theta, self.R_goal, task.r_cm)
        rows = [pos - task.goal_ee]  # the goal joints' end effector (the IK solution's)
        jac = [J[:3]]
        if goal.rotation is not None:
            e = pin.log3(goal.rotation.T @ rot)
            rows.append(np.asarray(e))
            jac.append(np.asarray(pin.Jlog3(goal.rotation.T @ rot)) @ rot.T @ J[3:])
        r, Jm = np.concatenate(rows), np.vstack(jac)
        # of [position xyz, rotation xyz]: the workspace axes and the axes the base turns about
        axes = range(3)
        rows_kept = list(axes[: self.kind.workspace_dim]) + [3 + a for a in
                                                             axes[self.kind.rotation_axes]]
        keep = [k for k in rows_kept if k < r.size]
        return r[keep], Jm[keep]

    def linearise(self, ev: Evaluation, rows: IntArray | None = None
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Jacobians wrt X (flattened K·n, row-major) of the attitude, EE and clearance rows.

        Args:
            ev: the evaluation.
            rows: the proximity rows to differentiate (default: all of them; the SQP keeps
                only a few per pair, :func:`~.subproblem.select_rows`).
        """
        K, n = self.path.K, self.chaser.n_joints
        smp = ev.smp
        xi = attitude_variation(self.kind, self.kin, smp, ev.X, self.smp_mid, ev.attitude.R)
        J_att = self.kind.residual_variation(ev.r_att, ev.attitude.R[-1], xi[-1])
        J_att = J_att.reshape(self.d_att, K * n)
        if self.free_goal:
            Jg = self._ee(self.task.goal_joints + ev.X[-1])[1]
            J_ee3 = np.zeros((Jg.shape[0], K, n))
            J_ee3[:, -1, :] = Jg
            J_ee = J_ee3.reshape(-1, K * n)
            if self.capture is not None:
                J_ee = np.vstack([J_ee, self.capture.jacobian(ev.X)])
        else:
            J_ee = np.zeros((0, K * n))
        prox = ev.prox if rows is None else ev.prox.subset(rows)
        if self.clearance is not None and prox.distance.size:
            G = self.clearance.gradients(prox, ev.theta, ev.attitude.R, ev.base,
                                         self.task.r_cm, smp.phi, xi)
            J_d = G.reshape(-1, K * n)
        else:
            J_d = np.zeros((0, K * n))
        return J_att, J_ee, J_d


def _no_proximity(N: int) -> Proximity:
    e3 = np.zeros((0, 3))
    return Proximity(np.zeros(0, int), np.zeros(0, int), np.zeros(0), e3, e3, e3,
                     np.full(N, np.inf))
