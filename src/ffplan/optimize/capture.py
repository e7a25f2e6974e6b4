"""Capture of a moving grasp frame: the timing, and the velocity rows of the optimiser.

With zero momentum the satellite's attitude depends only on the joint path's geometry, so the
path is still optimised as a curve θ(u), u ∈ [0, 1]; a capture fixes its timing u = s(t) on
[0, t_c] (:class:`CaptureTiming`): at rest with zero acceleration at t = 0 and arriving at
the rate ṡ(t_c) = σ / t_c. The end effector then moves at t_c with the twist

    [v; ω] = J*(θ_c, R_c)·θ'(1)·σ / t_c,

J* the generalised (zero-momentum) Jacobian of :func:`end_effector_twist_map`: the arm's own
Jacobian at the fixed system CoM plus the satellite's rotation ω_b = R·A_ω(θ)·θ̇ that zero
angular momentum imposes (v_ee = J_v·θ̇ + ω_b × (p_ee − r_cm), ω_ee = J_ω·θ̇ + ω_b). Matched
velocity at capture is then a condition on the path's end tangent (:class:`CaptureRows`):

    J*(θ_c)·θ'(1) − (t_c / σ)·twist_grasp(t_c) = 0,

its linear rows always, its angular rows when the grasp frame's attitude is matched. A path of
a capture has a free end (``SplinePath(free_end=True)``), so θ'(1) is free.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.optimize.edges import SeedClock
from ffplan.optimize.path import SplinePath, resample
from ffplan.robot.ik import end_effector_pose
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import final_attitude
from ffplan.task import CaptureGoal, Task

#: the arrival rate ds/dτ at τ = t/t_c = 1, over the mean rate (1: the path arrives at its
#: mean speed; the quintic is monotone for σ ≤ 2.5)
SIGMA = 1.0
#: joint step (rad) of the finite differences of J* over the goal joints
FD_STEP_RAD = 1e-6


@dataclass(frozen=True)
class CaptureTiming:
    """The timing u = s(t) of a capture on [0, T]: at rest until ``start``, then a quintic.

    s(τ) = a₃τ³ + a₄τ⁴ + a₅τ⁵ with τ = (t − start) / (T − start);
    s(0) = s'(0) = s''(0) = 0 (from rest, zero acceleration), s(1) = 1, s'(1) = σ, s''(1) = 0
    (derivatives in τ): a₃ = 10 − 4σ, a₄ = 7σ − 15, a₅ = 6 − 3σ. For 0 ≤ σ ≤ 2.5, s' ≥ 0
    on [0, 1] (s'(τ) = τ²·(3a₃ + 4a₄τ + 5a₅τ²), a quadratic positive on [0, 1]).

    Attributes:
        T: the capture time t_c (s).
        start: when the motion starts (s; the chaser waits at rest before it).
        sigma: the end rate s'(1).
    """

    T: float
    start: float = 0.0
    sigma: float = SIGMA

    @property
    def _a(self) -> tuple[float, float, float]:
        s = self.sigma
        return 10.0 - 4.0 * s, 7.0 * s - 15.0, 6.0 - 3.0 * s

    @property
    def span(self) -> float:
        """The motion's duration T − start (s)."""
        return self.T - self.start

    def _tau(self, t: FloatArray) -> FloatArray:
        return np.clip((np.asarray(t, dtype=float) - self.start) / self.span, 0.0, 1.0)

    def u(self, t: FloatArray) -> FloatArray:
        """Path parameters u = s(τ) at times t (s)."""
        a3, a4, a5 = self._a
        tau = self._tau(t)
        return np.asarray(tau**3 * (a3 + tau * (a4 + tau * a5)))

    def rate(self, t: FloatArray) -> FloatArray:
        """du/dt (1/s) at times t."""
        a3, a4, a5 = self._a
        tau = self._tau(t)
        return np.asarray(tau**2 * (3 * a3 + tau * (4 * a4 + tau * 5 * a5)) / self.span)

    def acceleration(self, t: FloatArray) -> FloatArray:
        """d²u/dt² (1/s²) at times t."""
        a3, a4, a5 = self._a
        tau = self._tau(t)
        return np.asarray(tau * (6 * a3 + tau * (12 * a4 + tau * 20 * a5)) / self.span**2)

    def time(self, u: FloatArray) -> FloatArray:
        """Times t (s) of path parameters u (the inverse of :meth:`u`, by bisection).

        u = 0 gives the start of the motion (the chaser rests at u = 0 before it).
        """
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        lo, hi = np.full_like(u, self.start), np.full_like(u, self.T)
        for _ in range(60):  # 2⁻⁶⁰·T: exact to the last bits of any t_c a scenario allows
            mid = 0.5 * (lo + hi)
            below = self.u(mid) < u
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        return np.asarray(0.5 * (lo + hi))


def end_effector_twist_map(task: Task, kin: BatchKinematics, theta: FloatArray,
                           R_base: FloatArray) -> FloatArray:
    """J* (6, n): the end effector's twist [v; ω] in CS_ine per joint rate, zero momentum.

    Args:
        task: the chaser and the system CoM.
        kin: batched kinematics of the chaser (its zero-momentum map).
        theta: (n,) joints.
        R_base: the satellite's rotation in CS_ine.
    """
    position, _, J = end_effector_pose(task.chaser, theta, R_base, task.r_cm)
    A = kin.momentum_map(np.asarray(theta, dtype=float)[None, :])[0]  # [v; ω] base frame
    W = R_base @ A[3:6]  # the satellite's angular velocity in CS_ine per joint rate
    lever = position - task.r_cm
    v = J[:3] + np.cross(W.T, lever).T  # ω_b × (p_ee − r_cm), column by column
    return np.vstack([v, J[3:] + W])


def grasp_twist(capture: CaptureGoal) -> tuple[FloatArray, FloatArray]:
    """(v (3,), ω (3,)) of the grasp frame at the capture time, in CS_ine."""
    v, w = capture.grasp.twist(np.array([capture.t_c]))
    return np.asarray(v[0]), np.asarray(w[0])


def matched_twist(task: Task) -> FloatArray:
    """The grasp frame's twist at t_c, in the rows the capture matches (``rows_of``)."""
    assert task.capture is not None
    return np.concatenate(grasp_twist(task.capture))[CaptureRows.rows_of(task)]


def capture_timing(task: Task, kin: BatchKinematics, R_goal: FloatArray) -> CaptureTiming:
    """The timing of a capture: its motion lasts σ·L / |θ̇_c|, within [t_c / 4, t_c].

    L is the straight joint distance start → goal and θ̇_c the least joint rate that gives the
    grasp frame's twist at the goal joints (J*'s pseudo-inverse): the path then arrives at
    about its mean speed (its end tangent about as long as the path), which a path without
    detours can do. A target whose grasp frame moves slowly takes the whole of [0, t_c]; a
    fast one has the chaser wait at rest first (the motion is no shorter than t_c / 4). A
    capture's own ``motion_start_s`` replaces the rule.
    """
    capture = task.capture
    assert capture is not None
    T = capture.t_c
    if capture.motion_start_s is not None:
        return CaptureTiming(T, capture.motion_start_s)
    rows = CaptureRows.rows_of(task)
    Jstar = end_effector_twist_map(task, kin, task.goal_joints, R_goal)[rows]
    rate = float(np.linalg.norm(np.linalg.pinv(Jstar) @ matched_twist(task)))
    length = float(np.linalg.norm(task.goal_joints - task.start_joints))
    span = T if rate <= 0.0 else float(np.clip(SIGMA * length / rate, 0.25 * T, T))
    return CaptureTiming(T, T - span)


def capture_timing_of(task: Task) -> CaptureTiming:
    """:func:`capture_timing` of a capture task, to its goal joints."""
    kind = task.chaser.kind
    return capture_timing(task, BatchKinematics(task.chaser.model, kind),
                          kind.matrix(kind.element(task.goal_att)))


def seed_attitude(task: Task, waypoints: FloatArray) -> FloatArray:
    """The satellite attitude (state coordinates) a seed's joint path leaves (zero momentum).

    A free attitude (``task.base_goal.free``) aims each seed at it.
    """
    kind = task.chaser.kind
    _, theta = resample(waypoints, SEED_ATTITUDE_SAMPLES)
    end = final_attitude(BatchKinematics(task.chaser.model, kind), theta[None],
                         kind.element(task.start_att))
    return np.asarray(kind.coords(np.asarray(end)[0]), dtype=float)


#: samples of a seed's joint path whose final attitude a free attitude's seed aims at
SEED_ATTITUDE_SAMPLES = 2001

#: a capture's seeds are checked in snapshots of the scene this far apart in obstacle motion (m)
SEED_SNAPSHOT_M = 0.05


def seed_clock(task: Task, goal: FloatArray) -> SeedClock | None:
    """The times a capture's seeds to ``goal`` are checked at (None: no obstacle moves).

    A configuration is timed by its progress from the start to ``goal`` under the capture's
    timing (:func:`capture_timing`); the snapshots are ``SEED_SNAPSHOT_M`` of obstacle motion
    apart (at its speed bound).
    """
    capture, moving = task.capture, task.scene.moving
    if capture is None or moving is None:
        return None
    timing = capture_timing_of(task.toward(goal))
    speed = moving.speed_bound_m_s
    spacing = capture.t_c if speed <= 0.0 else min(capture.t_c, SEED_SNAPSHOT_M / speed)
    return SeedClock(task.scene, task.start_joints, goal, timing.time, capture.t_c, spacing)


class CaptureRows:
    """The matched-velocity rows of a capture on a free-end spline path.

    Args:
        task: the task (``task.capture`` set).
        kin: batched kinematics of the chaser.
        path: the spline basis (``free_end``).
        R_goal: the satellite's rotation at t_c (the goal attitude).
    """

    def __init__(self, task: Task, kin: BatchKinematics, path: SplinePath,
                 R_goal: FloatArray) -> None:
        capture = task.capture
        assert capture is not None and path.free_end
        self.task, self.kin, self.path, self.R_goal = task, kin, path, R_goal
        self.rows = self.rows_of(task)
        twist = matched_twist(task)
        self.timing = capture_timing(task, kin, R_goal)
        # the twist the end tangent must give: (span / σ)·twist, m and rad per unit of u
        self.target = (self.timing.span / self.timing.sigma) * twist
        self.end = path.sample(np.array([1.0]))

    @staticmethod
    def rows_of(task: Task) -> IntArray:
        """The twist rows matched: linear ones; angular ones when the attitude is matched."""
        assert task.capture is not None
        kind = task.chaser.kind
        rows = list(range(kind.workspace_dim))
        if task.capture.match_attitude:
            rows += [3 + a for a in range(3)[kind.rotation_axes]]
        return np.array(rows)

    def _map(self, theta_end: FloatArray) -> FloatArray:
        return end_effector_twist_map(self.task, self.kin, theta_end, self.R_goal)[self.rows]

    def residual(self, X: FloatArray) -> FloatArray:
        """J*(θ(1))·θ'(1) − (t_c/σ)·twist_grasp (m, rad per unit u)."""
        theta_end = self.path.theta_goal + X[-1]
        return np.asarray(self._map(theta_end) @ self.end.dtheta(X)[0] - self.target)

    def jacobian(self, X: FloatArray) -> FloatArray:
        """(rows, K·n) d residual / dX (row-major X), J*'s dependence on θ(1) by differences."""
        K, n = X.shape
        theta_end = self.path.theta_goal + X[-1]
        tangent = self.end.dtheta(X)[0]
        Jstar = self._map(theta_end)
        out = np.zeros((self.rows.size, K, n))
        out += Jstar[:, None, :] * self.end.dphi[0][None, :, None]  # θ'(1) = … + Σ_k φ'_k X_k
        for j in range(n):  # θ(1) = goal + X[-1]: J*(θ(1)) moves with the goal shift
            step = np.zeros(n)
            step[j] = FD_STEP_RAD
            d = (self._map(theta_end + step) - self._map(theta_end - step)) @ tangent
            out[:, -1, j] += d / (2 * FD_STEP_RAD)
        return out.reshape(self.rows.size, K * n)


def output_times(timing: CaptureTiming, sample_dt: float, theta_rate: float,
                 max_joint_step_rad: float) -> FloatArray:
    """Output sample times (s) on [0, t_c], uniform.

    At most ``sample_dt`` apart, and close enough that no joint moves more than
    ``max_joint_step_rad`` between rows (``theta_rate``: the largest |dθ/du| along the path).
    """
    T = timing.T
    peak_rate = float(np.max(timing.rate(np.linspace(timing.start, T, 201))))
    n = max(int(np.ceil(T / sample_dt)), int(np.ceil(theta_rate * peak_rate * T
                                                       / max_joint_step_rad)), 2)
    return np.linspace(0.0, T, n + 1)


def capture_output(path: SplinePath, rows: CaptureRows, X: FloatArray, sample_dt: float,
                   max_joint_step_rad: float) -> FloatArray:
    """The output samples' path parameters u of a capture: uniform in time on [0, t_c]."""
    u_dense = np.linspace(0.0, 1.0, 2001)
    theta_rate = float(np.max(np.abs(path.sample(u_dense).dtheta(X))))
    t = output_times(rows.timing, sample_dt, theta_rate, max_joint_step_rad)
    u = rows.timing.u(t)
    u[-1] = 1.0  # the end exactly (the quintic's last value rounds to 1 − 1e-16)
    return u


@dataclass(frozen=True)
class TimedRows:
    """The output rows of a capture with their timing.

    Attributes:
        t: (N,) times (s), uniform from 0 to t_c.
        dtheta, ddtheta: (N, n) joint rates (rad/s) and accelerations (rad/s²).
    """

    t: FloatArray
    dtheta: FloatArray
    ddtheta: FloatArray


def timed_rows(path: SplinePath, rows: CaptureRows, X: FloatArray, u: FloatArray
               ) -> TimedRows:
    """Rates and accelerations of the path at the output samples u under the capture timing."""
    timing = rows.timing
    t = np.linspace(0.0, timing.T, u.size)  # u came from these times (capture_output)
    smp = path.sample(u)
    d1 = smp.dtheta(X)  # dθ/du
    d2 = path.second_derivative(u, X)
    rate, acc = timing.rate(t), timing.acceleration(t)
    return TimedRows(t, d1 * rate[:, None], d2 * (rate**2)[:, None] + d1 * acc[:, None])
