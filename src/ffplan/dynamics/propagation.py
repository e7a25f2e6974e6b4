"""Batched RK4 propagation of eq. 17 under the paper's control law (the planner's hot loop).

The free-floating dynamics with zero base wrench do not depend on the base pose when the base
velocity is expressed in the base frame (no gravity, no external force): ABA is evaluated with
the base at the origin and the joints θ, and the base attitude is integrated from the body
angular velocity. One call propagates a batch of B start states, each under its own bang-bang
sign vector and time direction; each row's k_RK steps run in compiled code, with the
articulated-body algorithm on the chaser's bodies as the forward dynamics.

Control law (section 4): for the first k_RK/2 steps u_i = ±u_RRT; for the remaining k_RK/2
steps u = G_RRT·θ̇ evaluated at every RK4 stage. Integrated backward in time (tree B, dt < 0)
the damping term is applied as u = sign(dt)·G_RRT·θ̇ so that it damps in the direction of
integration (taken literally it would amplify the joint rates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffplan._threads import DEFAULT_THREADS
from ffplan._types import FloatArray
from ffplan.dynamics import _rk4_rows as _rows
from ffplan.dynamics.rigid_body import rigid_bodies
from ffplan.robot.chaser import ChaserModel


def default_threads() -> int:
    """Threads of the batched calls when none is asked for: one (:mod:`ffplan._threads`)."""
    return DEFAULT_THREADS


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

    Each row is integrated start to end by compiled code (:mod:`ffplan.dynamics._rk4_rows`)
    whose forward dynamics is the articulated-body algorithm on the chaser's bodies
    (:mod:`ffplan.dynamics.rigid_body`): in 2D spatial algebra for a planar chaser, in 6D
    otherwise. It agrees with ``pin.aba`` to rounding (``tests/dynamics/test_aba_kernels.py``).
    A row's result depends on that row alone, so it is the same on any number of threads.

    Args:
        chaser: the system.
        n_threads: threads over which the rows are split (default: one).
    """

    def __init__(self, chaser: ChaserModel, n_threads: int | None = None) -> None:
        self.chaser = chaser
        self.model = chaser.model
        self.n_threads = n_threads or default_threads()
        self.nvb = chaser.nv_base
        self.n = chaser.n_joints
        self.quaternion = not chaser.kind.kernel_code  # the base kind as the kernels take it
        b = rigid_bodies(chaser)
        self.bodies = (b.planar, b.parent, b.joint, b.planar_frame, b.inertia3, b.rotation,
                       b.translation, b.axis, b.inertia6)
        self.evaluations = 0  # forward-dynamics evaluations (4 per RK4 step and row)
        self._no_history = np.empty((0, 0, 0))

    def _pack(self, state: BatchState) -> FloatArray:
        return np.concatenate([state.theta, state.v, state.att], axis=1)

    def _unpack(self, x: FloatArray) -> BatchState:
        n, nv = self.n, self.model.nv
        return BatchState(x[:, :n], x[:, n : n + nv], x[:, n + nv :])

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
        x = self._pack(state)
        rows = x.shape[0]
        h = np.ascontiguousarray(np.broadcast_to(np.asarray(dt, dtype=float), (rows,)))
        damp = np.sign(h) * g_rrt
        tau_bang = np.ascontiguousarray(signs * u_rrt, dtype=float)
        out = np.empty_like(x)
        hist = np.empty((rows, k_rk, x.shape[1])) if record else self._no_history
        args = (x, h, tau_bang, damp, k_rk, self.nvb, self.quaternion, self.bodies, out, hist,
                record)
        if self.n_threads > 1 and rows > 1:
            _rows.propagate_parallel(*args, min(self.n_threads, rows))
        else:
            _rows.propagate(*args)
        self.evaluations += 4 * k_rk * rows
        history = [state, *(self._unpack(hist[:, i]) for i in range(k_rk))] if record else []
        return self._unpack(out), history


def bang_bang_signs(n: int) -> FloatArray:
    """All 2^n sign vectors of the bang-bang phase, shape (2^n, n), first row all +1."""
    idx = np.arange(2**n)[:, None]
    bits = (idx >> np.arange(n - 1, -1, -1)[None, :]) & 1
    return 1.0 - 2.0 * bits.astype(float)
