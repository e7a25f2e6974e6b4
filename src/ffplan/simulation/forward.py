"""Forward simulation of the torque profile with a joint PD tracking loop (Fig. 2).

The full free-floating state (base pose included) is integrated with RK4 on eq. 17 (``pin.aba``,
zero base wrench), the configuration advanced on the manifold with ``pin.integrate``. The joint
torque is the planned feed-forward plus u_PD = H*(θ)·[K_p(θ_ref − θ) + K_d(θ̇_ref − θ̇)], the
reference linearly interpolated between trajectory samples. Scaling the PD term by the reduced
(zero-momentum) joint inertia H* = M_θθ − M_θb M_bb⁻¹ M_bθ, updated every step, makes K_p and K_d
accelerations per unit error (s⁻², s⁻¹): the same gains track a 0.1 kg wrist and a 5 kg
shoulder alike, and stay inside RK4's stability region for any arm. Returns the states, so
momentum and CoM drift can be measured.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.robot.chaser import ChaserModel


@dataclass(frozen=True)
class ForwardResult:
    """Simulated motion.

    Attributes:
        t: times (s).
        q: (N, nq) configurations.
        v: (N, nv) velocities (base twist in CS_s).
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray


@dataclass(frozen=True)
class TorqueReference:
    """The planned motion a simulation tracks, sampled in time.

    Attributes:
        t: reference times (s).
        theta: (N, n) reference joints (rad).
        dtheta: (N, n) reference joint rates (rad/s).
        tau_ff: (N, n) feed-forward torques (N·m).
    """

    t: FloatArray
    theta: FloatArray
    dtheta: FloatArray
    tau_ff: FloatArray


@dataclass(frozen=True)
class TrackingOptions:
    """The PD tracking loop and the integration step.

    Attributes:
        kp: proportional gain (s⁻², scaled by H*); 0 disables the loop.
        kd: derivative gain (s⁻¹, scaled by H*).
        dt: integration step (s).
    """

    kp: float = 100.0
    kd: float = 20.0
    dt: float = 1e-3


def simulate_torques(chaser: ChaserModel, q0: FloatArray, v0: FloatArray,
                     reference: TorqueReference, options: TrackingOptions | None = None
                     ) -> ForwardResult:
    """Integrate eq. 17 under feed-forward torques plus joint PD tracking.

    Args:
        chaser: the system.
        q0: initial Pinocchio configuration.
        v0: initial Pinocchio velocity.
        reference: the joints, rates and feed-forward torques tracked.
        options: the PD gains and the step (default :class:`TrackingOptions`).
    """
    model = chaser.model
    opts = options or TrackingOptions()
    loop = _TrackingLoop(chaser, reference, opts.kp, opts.kd)
    T = float(reference.t[-1])
    steps = max(int(np.ceil(T / opts.dt)), 1)
    h = T / steps
    qs = np.empty((steps + 1, model.nq))
    vs = np.empty((steps + 1, model.nv))
    q, v = np.array(q0, dtype=float), np.array(v0, dtype=float)
    qs[0], vs[0] = q, v
    for i in range(steps):
        if opts.kp or opts.kd:
            loop.H = loop.reduced_inertia(q)
        q, v = _rk4_step(model, loop.accel, i * h, h, q, v)
        qs[i + 1], vs[i + 1] = q, v
    return ForwardResult(np.linspace(0.0, T, steps + 1), qs, vs)


AccelFn = Callable[[float, FloatArray, FloatArray], FloatArray]


def _rk4_step(model: pin.Model, accel: AccelFn, t: float, h: float, q: FloatArray,
              v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """One RK4 step (s) of (q, v), q advanced on the manifold with ``pin.integrate``."""
    a1 = accel(t, q, v)
    q2, v2 = pin.integrate(model, q, 0.5 * h * v), v + 0.5 * h * a1
    a2 = accel(t + 0.5 * h, q2, v2)
    q3, v3 = pin.integrate(model, q, 0.5 * h * v2), v + 0.5 * h * a2
    a3 = accel(t + 0.5 * h, q3, v3)
    q4, v4 = pin.integrate(model, q, h * v3), v + h * a3
    a4 = accel(t + h, q4, v4)
    q_next = pin.integrate(model, q, h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4))
    return q_next, v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)


class _TrackingLoop:
    """Eq. 17 under the feed-forward torque plus u_PD = H*·[K_p(θ_ref − θ) + K_d(θ̇_ref − θ̇)].

    Attributes:
        H: the reduced joint inertia H* the PD term is scaled by (kg·m²), set by the caller
            once per step (the identity until then).
    """

    def __init__(self, chaser: ChaserModel, reference: TorqueReference, kp: float, kd: float
                 ) -> None:
        self.model = chaser.model
        self.data = self.model.createData()
        self.nvb, self.nqb = chaser.nv_base, chaser.nq_base
        self.t_ref = np.ascontiguousarray(reference.t, dtype=float)
        # one contiguous array per joint: np.interp copies a strided column on every call,
        # which made the copies most of a simulation's time
        self._columns = [[np.ascontiguousarray(a[:, j], dtype=float) for j in range(a.shape[1])]
                         for a in (reference.theta, reference.dtheta, reference.tau_ff)]
        self.kp, self.kd = kp, kd
        self.H = np.eye(chaser.n_joints)

    def reference(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """θ_ref, θ̇_ref and the feed-forward torque at t (s), linear between samples."""
        th, dth, tf = (np.array([np.interp(t, self.t_ref, col) for col in cols])
                       for cols in self._columns)
        return th, dth, tf

    def reduced_inertia(self, q: FloatArray) -> FloatArray:
        """H* = M_θθ − M_θb M_bb⁻¹ M_bθ at q (kg·m²)."""
        nvb = self.nvb
        M = np.array(pin.crba(self.model, self.data, q))
        M = np.triu(M) + np.triu(M, 1).T
        return M[nvb:, nvb:] - M[nvb:, :nvb] @ np.linalg.solve(M[:nvb, :nvb], M[:nvb, nvb:])

    def accel(self, t: float, q: FloatArray, v: FloatArray) -> FloatArray:
        """q̇_v of eq. 17 (``pin.aba``, zero base wrench) under the loop's joint torque."""
        th, dth, tf = self.reference(t)
        nvb = self.nvb
        u = tf + self.H @ (self.kp * (th - q[self.nqb :]) + self.kd * (dth - v[nvb:]))
        tau = np.zeros(self.model.nv)
        tau[nvb:] = u
        return np.array(pin.aba(self.model, self.data, q, v, tau))
