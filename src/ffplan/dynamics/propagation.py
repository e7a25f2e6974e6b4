"""Batched RK4 propagation of eq. 17 under the paper's control law (the planner's hot loop).

The free-floating dynamics with zero base wrench do not depend on the base pose when the base
velocity is expressed in the base frame (no gravity, no external force): ABA is evaluated with
the base at the origin and the joints θ, and the base attitude is integrated from the body
angular velocity. One call propagates a batch of B start states, each under its own bang-bang
sign vector and time direction, with ``pin.abaInParallel`` for all B at every RK4 stage.

Control law (section 4): for the first k_RK/2 steps u_i = ±u_RRT; for the remaining k_RK/2
steps u = G_RRT·θ̇ evaluated at every RK4 stage. Integrated backward in time (tree B, dt < 0)
the damping term is applied as u = sign(dt)·G_RRT·θ̇ so that it damps in the direction of
integration (taken literally it would amplify the joint rates).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.dynamics.attitude import quat_rate
from ffplan.robot.chaser import ChaserModel


def default_threads() -> int:
    """Worker threads for batched Pinocchio calls: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


@dataclass
class BatchState:
    """A batch of B full states in integration coordinates.

    Attributes:
        theta: joint positions (B, n), rad.
        v: Pinocchio velocities (B, nv): base twist in CS_s, then θ̇.
        att: planar yaw ψ (B, 1) or quaternion (B, 4) of the base.
    """

    theta: FloatArray
    v: FloatArray
    att: FloatArray

    def copy(self) -> BatchState:
        """A deep copy."""
        return BatchState(self.theta.copy(), self.v.copy(), self.att.copy())


class BatchPropagator:
    """RK4 propagation of many free-floating states at once.

    Args:
        chaser: the system.
        n_threads: threads for ``pin.abaInParallel`` (default: all available cores).
    """

    def __init__(self, chaser: ChaserModel, n_threads: int | None = None) -> None:
        self.chaser = chaser
        self.model = chaser.model
        self.n_threads = n_threads or default_threads()
        self.pool = pin.ModelPool(self.model, self.n_threads)
        self.nvb = chaser.nv_base
        self.nqb = chaser.nq_base
        self.n = chaser.n_joints
        self.planar = chaser.base == "planar"
        self._q_buffers: dict[int, FloatArray] = {}
        self.evaluations = 0

    def _q_buffer(self, batch: int) -> FloatArray:
        buf = self._q_buffers.get(batch)
        if buf is None:
            buf = np.tile(self.chaser.neutral_q(), (batch, 1))
            self._q_buffers[batch] = buf
        return buf

    def acceleration(self, theta: FloatArray, v: FloatArray, tau_joints: FloatArray) -> FloatArray:
        """Forward dynamics (eq. 17, zero base wrench) for a batch: v̇ of shape (B, nv)."""
        batch = theta.shape[0]
        q = self._q_buffer(batch)
        q[:, self.nqb :] = theta
        tau = np.zeros((batch, self.model.nv))
        tau[:, self.nvb :] = tau_joints
        a = np.empty((batch, self.model.nv))
        vc = np.ascontiguousarray(v)
        pin.abaInParallel(self.n_threads, self.pool, q.T, vc.T, tau.T, a.T)
        self.evaluations += batch
        return a

    def _derivative(
        self, theta: FloatArray, v: FloatArray, att: FloatArray, tau: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        a = self.acceleration(theta, v, tau)
        dtheta = v[:, self.nvb :]
        if self.planar:
            datt = v[:, 2:3]
        else:
            datt = quat_rate(att, v[:, 3:6])
        return dtheta, a, datt

    def step(
        self,
        state: BatchState,
        dt: FloatArray,
        signs: FloatArray | None,
        u_rrt: float,
        g_rrt: float,
    ) -> BatchState:
        """One RK4 step; bang-bang torques ``signs·u_rrt`` or, when ``signs`` is None, damping."""
        h = dt[:, None]
        damp = np.sign(dt)[:, None] * g_rrt

        def torque(v: FloatArray) -> FloatArray:
            if signs is None:
                return damp * v[:, self.nvb :]
            return signs * u_rrt

        th, v, at = state.theta, state.v, state.att
        k1 = self._derivative(th, v, at, torque(v))
        th2, v2, at2 = th + 0.5 * h * k1[0], v + 0.5 * h * k1[1], at + 0.5 * h * k1[2]
        k2 = self._derivative(th2, v2, at2, torque(v2))
        th3, v3, at3 = th + 0.5 * h * k2[0], v + 0.5 * h * k2[1], at + 0.5 * h * k2[2]
        k3 = self._derivative(th3, v3, at3, torque(v3))
        th4, v4, at4 = th + h * k3[0], v + h * k3[1], at + h * k3[2]
        k4 = self._derivative(th4, v4, at4, torque(v4))
        w = h / 6.0
        theta = th + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
        vel = v + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
        att = at + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
        if not self.planar:
            att /= np.linalg.norm(att, axis=1, keepdims=True)
        return BatchState(theta, vel, att)

    def propagate(
        self,
        state: BatchState,
        signs: FloatArray,
        dt: FloatArray,
        k_rk: int,
        u_rrt: float,
        g_rrt: float,
        record: bool = False,
    ) -> tuple[BatchState, list[BatchState]]:
        """Apply the control law for k_RK RK4 steps of size dt (per row, may be negative).

        Args:
            state: start states (B rows).
            signs: bang-bang sign vectors, shape (B, n), entries ±1.
            dt: step per row (s); negative integrates backward in time.
            k_rk: number of RK4 steps (even).
            u_rrt: bang-bang torque magnitude (N·m).
            g_rrt: damping gain (N·m·s/rad), negative.
            record: also return every intermediate state.

        Returns:
            The final states and, if ``record``, the k_RK + 1 states including the start.
        """
        half = k_rk // 2
        history = [state] if record else []
        for i in range(k_rk):
            state = self.step(state, dt, signs if i < half else None, u_rrt, g_rrt)
            if record:
                history.append(state)
        return state, history


def bang_bang_signs(n: int) -> FloatArray:
    """All 2^n sign vectors of the bang-bang phase, shape (2^n, n), first row all +1."""
    idx = np.arange(2**n)[:, None]
    bits = (idx >> np.arange(n - 1, -1, -1)[None, :]) & 1
    return 1.0 - 2.0 * bits.astype(float)
