"""Batched RK4 propagation of eq. 17 under the paper's control law (the planner's hot loop).

The free-floating dynamics with zero base wrench do not depend on the base pose when the base
velocity is expressed in the base frame (no gravity, no external force): ABA is evaluated with
the base at the origin and the joints θ, and the base attitude is integrated from the body
angular velocity. One call propagates a batch of B start states, each under its own bang-bang
sign vector and time direction (:class:`BatchPropagator`: compiled rows on a 2D
articulated-body kernel for a planar chaser, ``pin.abaInParallel`` per RK4 stage otherwise).

Control law (section 4): for the first k_RK/2 steps u_i = ±u_RRT; for the remaining k_RK/2
steps u = G_RRT·θ̇ evaluated at every RK4 stage. Integrated backward in time (tree B, dt < 0)
the damping term is applied as u = sign(dt)·G_RRT·θ̇ so that it damps in the direction of
integration (taken literally it would amplify the joint rates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan._threads import DEFAULT_THREADS
from ffplan._types import FloatArray
from ffplan.dynamics import _rk4_kernel as _rk4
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

    A planar chaser whose arm moves in the plane is integrated row by row, start to end, in
    compiled code (:mod:`ffplan.dynamics._rk4_rows`) on an articulated-body algorithm in 2D
    spatial algebra read from its bodies (:mod:`ffplan.dynamics.rigid_body`); it agrees with
    ``pin.aba`` to rounding (``tests/dynamics/test_aba_kernels.py``). Any other chaser (the 3D
    arms) is integrated stage by stage with ``pin.abaInParallel`` for all rows and compiled
    arithmetic around it (:mod:`ffplan.dynamics._rk4_kernel`). Either way a row's result
    depends on that row alone: the same on any number of threads and in any batch.

    Args:
        chaser: the system.
        n_threads: threads over which the rows are split (default: one).
    """

    def __init__(self, chaser: ChaserModel, n_threads: int | None = None) -> None:
        self.chaser = chaser
        self.model = chaser.model
        self.n_threads = n_threads or default_threads()
        self.nvb = chaser.nv_base
        self.nqb = chaser.nq_base
        self.n = chaser.n_joints
        self.kernel_code = chaser.kind.layout.planar_root  # the base kind as the kernels take it
        b = rigid_bodies(chaser)
        #: the bodies of the compiled planar kernel, or None (Pinocchio's ABA per stage)
        self.planar_bodies = (b.parent, b.joint, b.planar_frame, b.inertia3) if b.planar \
            else None
        self.pool = None if b.planar else pin.ModelPool(self.model, self.n_threads)
        self._buffers_by_size: dict[int, tuple[FloatArray, FloatArray]] = {}
        self.evaluations = 0  # forward-dynamics evaluations (4 per RK4 step and row)
        self._no_torque = np.zeros((1, self.n))  # the bang-bang argument in damping stages
        self._no_history = np.empty((0, 0, 0))

    def _buffers(self, batch: int) -> tuple[FloatArray, FloatArray]:
        """Per batch size: configurations (base at the origin) and torques (zero on the base)."""
        bufs = self._buffers_by_size.get(batch)
        if bufs is None:
            bufs = (np.tile(self.chaser.neutral_q(), (batch, 1)), np.zeros((batch, self.model.nv)))
            self._buffers_by_size[batch] = bufs
        return bufs

    # The stage-wise integrator works on packed rows [θ, v, attitude]; the arithmetic around
    # each ABA call is compiled (ffplan.dynamics._rk4_kernel).
    def _pack(self, state: BatchState) -> FloatArray:
        return np.concatenate([state.theta, state.v, state.att], axis=1)

    def _unpack(self, x: FloatArray) -> BatchState:
        n, nv = self.n, self.model.nv
        return BatchState(x[:, :n], x[:, n : n + nv], x[:, n + nv :])

    def _derivative(self, x: FloatArray, tau_bang: FloatArray | None, damp: FloatArray
                    ) -> FloatArray:
        """d/dt of packed rows under bang-bang torques, or damping when ``tau_bang`` is None."""
        batch, nv = x.shape[0], self.model.nv
        q, tau = self._buffers(batch)
        vc = np.empty((batch, nv))
        bang = tau_bang is not None
        _rk4.aba_inputs(x, self.n, nv, self.nqb, self.nvb, q, vc, tau,
                        tau_bang if bang else self._no_torque, damp, bang)
        a = np.empty((batch, nv))
        pin.abaInParallel(self.n_threads, self.pool, q.T, vc.T, tau.T, a.T)
        self.evaluations += batch
        return _rk4.derivative_rows(x, a, self.n, nv, self.nvb, self.kernel_code)

    def _step_packed(self, x: FloatArray, h: FloatArray, tau_bang: FloatArray | None,
                     damp: FloatArray) -> FloatArray:
        k1 = self._derivative(x, tau_bang, damp)
        k2 = self._derivative(_rk4.stage(x, h, 0.5, k1), tau_bang, damp)
        k3 = self._derivative(_rk4.stage(x, h, 0.5, k2), tau_bang, damp)
        k4 = self._derivative(_rk4.stage(x, h, 1.0, k3), tau_bang, damp)
        return _rk4.combine(x, h, k1, k2, k3, k4, self.n + self.model.nv,
                            self.kernel_code)

    def _rows_compiled(self, x: FloatArray, h: FloatArray, tau_bang: FloatArray,
                       damp: FloatArray, k_rk: int, record: bool
                       ) -> tuple[FloatArray, FloatArray]:
        """Every row's k_RK steps in compiled code: the end rows and the (B, k_RK, dim) steps."""
        rows = x.shape[0]
        out = np.empty_like(x)
        hist = np.empty((rows, k_rk, x.shape[1])) if record else self._no_history
        args = (x, h[:, 0].copy(), np.ascontiguousarray(tau_bang), damp[:, 0].copy(), k_rk,
                self.planar_bodies, out, hist, record)
        if self.n_threads > 1 and rows > 1:
            _rows.propagate_parallel(*args, min(self.n_threads, rows))
        else:
            _rows.propagate(*args)
        self.evaluations += 4 * k_rk * rows
        return out, hist

    def propagate_rows(self, x: FloatArray, signs: FloatArray, dt: FloatArray, k_rk: int,
                       u_rrt: float, g_rrt: float) -> FloatArray:
        """The end rows of :meth:`propagate` from packed rows [θ, v, attitude] (B, dim).

        For a chaser of compiled planar rows (``planar_bodies``): the same arithmetic, without
        splitting the rows into a :class:`BatchState` and packing them again.
        """
        h = np.asarray(dt, dtype=float)[:, None]
        return self._rows_compiled(np.ascontiguousarray(x, dtype=float), h, signs * u_rrt,
                                   np.sign(h) * g_rrt, k_rk, False)[0]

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
        h = np.asarray(dt, dtype=float)[:, None]
        damp = np.sign(h) * g_rrt
        tau_bang = signs * u_rrt
        x = self._pack(state)
        if self.planar_bodies is not None:
            end, hist = self._rows_compiled(x, h, tau_bang, damp, k_rk, record)
            steps = [self._unpack(hist[:, i]) for i in range(k_rk)] if record else []
            return self._unpack(end), [state, *steps] if record else []
        history = [state] if record else []
        for i in range(k_rk):
            x = self._step_packed(x, h, tau_bang if i < half else None, damp)
            if record:
                history.append(self._unpack(x))
        return self._unpack(x), history


def bang_bang_signs(n: int) -> FloatArray:
    """All 2^n sign vectors of the bang-bang phase, shape (2^n, n), first row all +1."""
    idx = np.arange(2**n)[:, None]
    bits = (idx >> np.arange(n - 1, -1, -1)[None, :]) & 1
    return 1.0 - 2.0 * bits.astype(float)
