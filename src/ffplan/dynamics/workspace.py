"""Workspace quantities of the free-floating chaser for the potential-field baseline.

The APF planner (:mod:`ffplan.planning.apf`) works in the physical space: it needs the
end-effector position, the generalised Jacobian that maps joint rates to end-effector velocity
with the satellite reacting (zero momentum), the link–obstacle distances with their gradients
with respect to the joints, and one integration step of the free-floating dynamics under given
joint torques. :class:`ChaserWorkspace` computes them with Pinocchio and coal for the states of
:class:`~ffplan.dynamics.system.FreeFloatingSystem` (``[θ, v, att]``), so the planner itself never
imports Pinocchio.

Generalised Jacobian (Umetani and Yoshida). With zero momentum the base twist in CS_s is
v_b = M(θ)·θ̇ (``momentum_map``); a point fixed to a body then moves with
ṗ = J_b·v_b + J_θ·θ̇ = (J_b·M + J_θ)·θ̇ = J*·θ̇, with J_b, J_θ the base and joint columns of the
point's Jacobian (world axes) at the current configuration.

Distance gradients. For convex shapes the derivative of a pair's distance ρ is the relative
velocity of its witness points along the unit normal n = (p_a − p_b)/ρ, so
∂ρ/∂θ = nᵀ·(J*_a − J*_b) (J*_b = 0 for an obstacle).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.dynamics.state import momentum_map
from ffplan.dynamics.system import FreeFloatingSystem


@dataclass(frozen=True)
class WorkspaceQuantities:
    """What the potential field needs at one state.

    Attributes:
        ee_position: end-effector position in CS_ine (d,), m (d = 2 planar, 3 otherwise).
        ee_jacobian: generalised Jacobian of the end-effector position (d, n), m/rad.
        distances: distance of every checked pair (links vs obstacles, self pairs) (k,), m;
            ≤ 0 means contact or penetration.
        distance_gradients: ∂ρ/∂θ of each pair (k, n), m/rad.
    """

    ee_position: FloatArray
    ee_jacobian: FloatArray
    distances: FloatArray
    distance_gradients: FloatArray


def _skew(a: FloatArray) -> FloatArray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


class ChaserWorkspace:
    """End-effector kinematics, clearances and dynamics steps of a free-floating chaser.

    Implements :class:`ffplan.planning.apf.WorkspaceSystem`.

    Args:
        system: the free-floating system (model, collision scene, fixed CoM, state layout).
        gjk_tolerance_m: convergence tolerance of coal's distance queries (coal's default,
            1e-6 m, makes the repulsion jitter at the µm level; distances are cheap here).
    """

    def __init__(self, system: FreeFloatingSystem, gjk_tolerance_m: float = 1e-9) -> None:
        self.system = system
        self.chaser = system.chaser
        self.model = system.chaser.model
        self.data = self.model.createData()
        self.scene = system.scene
        self.geometry_model = system.scene.geometry_model
        self.geometry_data = self.geometry_model.createData()
        for request in self.geometry_data.distanceRequests:
            request.gjk_tolerance = gjk_tolerance_m
        self.n_joints = system.n
        self.kind = system.chaser.kind
        self.workspace_dim = self.kind.workspace_dim
        self.lower = np.asarray(system.lower, dtype=float)
        self.upper = np.asarray(system.upper, dtype=float)
        self.nvb = self.chaser.nv_base
        self._ee_frame = self.chaser.ee_frame_id
        self._geom_joint = [int(g.parentJoint) for g in self.geometry_model.geometryObjects]
        self._q_neutral = self.chaser.neutral_q()

    # -- state layout ------------------------------------------------------------------
    def theta(self, state: FloatArray) -> FloatArray:
        """Joint positions θ (n,) of a state."""
        return np.asarray(self.system.theta(state), dtype=float)

    def joint_rates(self, state: FloatArray) -> FloatArray:
        """Joint rates θ̇ (n,) of a state."""
        return np.asarray(self.system.velocity(state)[self.nvb :], dtype=float)

    # -- kinematics --------------------------------------------------------------------
    def _base_twist_map(self, theta: FloatArray) -> FloatArray:
        return momentum_map(self.chaser, theta)  # (nv_base, n): v_b = M·θ̇ in CS_s

    def _point_jacobian(self, joint: int, point_world: FloatArray, M: FloatArray) -> FloatArray:
        """Generalised Jacobian (3, n) of a point fixed to ``joint``'s body (0: the universe)."""
        if joint == 0:
            return np.zeros((3, self.n_joints))
        J = np.array(pin.getJointJacobian(self.model, self.data, joint,
                                          pin.LOCAL_WORLD_ALIGNED))
        origin = np.array(self.data.oMi[joint].translation)
        J_lin = J[:3] - _skew(point_world - origin) @ J[3:]
        return J_lin[:, : self.nvb] @ M + J_lin[:, self.nvb :]

    def evaluate(self, state: FloatArray, influence_m: float = np.inf) -> WorkspaceQuantities:
        """End-effector position and generalised Jacobian, pair distances and gradients.

        Args:
            state: ``[θ, v, att]``.
            influence_m: gradients are computed only for pairs closer than this (m); the
                others are left zero.
        """
        state = np.asarray(state, dtype=float)
        theta = self.theta(state)
        q = self.system.configurations(state[None, :])[0]
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        M = self._base_twist_map(theta)
        frame = model.frames[self._ee_frame]
        ee = np.array(data.oMf[self._ee_frame].translation)
        J_ee = self._point_jacobian(int(frame.parentJoint), ee, M)
        gm, gd = self.geometry_model, self.geometry_data
        k = len(gm.collisionPairs)
        dist = np.full(k, np.inf)
        grad = np.zeros((k, self.n_joints))
        if k:
            pin.updateGeometryPlacements(model, data, gm, gd)
            pin.computeDistances(gm, gd)
            for i, (pair, res) in enumerate(zip(gm.collisionPairs, gd.distanceResults,
                                                strict=True)):
                rho = float(res.min_distance)
                dist[i] = rho
                if rho >= influence_m:
                    continue
                pa = np.array(res.getNearestPoint1())
                pb = np.array(res.getNearestPoint2())
                gap = pa - pb
                norm = float(np.linalg.norm(gap))
                if norm < 1e-12:
                    continue
                normal = gap / norm if rho >= 0.0 else -gap / norm
                Ja = self._point_jacobian(self._geom_joint[pair.first], pa, M)
                Jb = self._point_jacobian(self._geom_joint[pair.second], pb, M)
                grad[i] = normal @ (Ja - Jb)
        d = self.workspace_dim
        return WorkspaceQuantities(ee[:d], J_ee[:d], dist, grad)

    def end_effector(self, state: FloatArray) -> FloatArray:
        """End-effector position (d,) in CS_ine."""
        q = self.system.configurations(np.asarray(state, dtype=float)[None, :])[0]
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array(self.data.oMf[self._ee_frame].translation)[: self.workspace_dim]

    # -- dynamics ----------------------------------------------------------------------
    def _derivative(self, theta: FloatArray, v: FloatArray, att: FloatArray,
                    tau_joints: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        # eq. 17 with zero base wrench; the base pose does not enter (no gravity)
        q = self._q_neutral.copy()
        q[self.chaser.nq_base :] = theta
        tau = np.zeros(self.model.nv)
        tau[self.nvb :] = tau_joints
        a = np.array(pin.aba(self.model, self.data, q, v, tau))
        datt = self.kind.coords_rate(att, v[self.kind.layout.omega_rows])
        return v[self.nvb :], a, datt

    def step(self, state: FloatArray, tau_nm: FloatArray, damping_nms: float,
             dt_s: float) -> FloatArray:
        """One RK4 step of the free-floating dynamics under joint torques.

        The torque is ``tau_nm`` (held over the step) minus ``damping_nms``·θ̇ (evaluated at
        every RK4 stage). The momentum of the state is conserved (zero base wrench).

        Args:
            state: ``[θ, v, att]`` (dim,).
            tau_nm: joint torques (n,), N·m.
            damping_nms: joint damping gain ≥ 0, N·m·s/rad.
            dt_s: step, s.
        """
        s = self.system
        th = np.array(s.theta(state), dtype=float)
        v = np.array(s.velocity(state), dtype=float)
        at = np.array(s.attitude(state), dtype=float)
        tau = np.asarray(tau_nm, dtype=float)
        nvb = self.nvb

        def f(th_: FloatArray, v_: FloatArray, at_: FloatArray
              ) -> tuple[FloatArray, FloatArray, FloatArray]:
            return self._derivative(th_, v_, at_, tau - damping_nms * v_[nvb:])

        h = float(dt_s)
        k1 = f(th, v, at)
        k2 = f(th + 0.5 * h * k1[0], v + 0.5 * h * k1[1], at + 0.5 * h * k1[2])
        k3 = f(th + 0.5 * h * k2[0], v + 0.5 * h * k2[1], at + 0.5 * h * k2[2])
        k4 = f(th + h * k3[0], v + h * k3[1], at + h * k3[2])
        w = h / 6.0
        th_n = th + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
        v_n = v + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
        at_n = at + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
        return np.asarray(s.pack(th_n, v_n, self.kind.normalized_coords(at_n)), dtype=float)
