"""Time parametrisation of a joint path and its torques (Alg. 1 l. 26, eq. 13).

With zero momentum the base attitude depends only on the geometric joint path, so the duration
can be chosen freely (section 4). Two timings of the same rows (:data:`TIMINGS`):

- ``uniform``: the spline's own timing stretched by one factor c. With no gravity every
  torque scales exactly by 1/c² and every rate by 1/c, which gives the shortest uniform
  duration within the torque and joint-rate limits directly.
- ``time-optimal``: the fastest timing within them (:mod:`ffplan.trajectory.time_optimal`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from ffplan._types import FloatArray
from ffplan.dynamics.inverse import joint_torques
from ffplan.robot.chaser import ChaserModel

#: the timings a scenario may ask for (``[trajectory] timing``)
TIMINGS = ("uniform", "time-optimal")


@dataclass(frozen=True)
class TimedTrajectory:
    """Joint trajectory sampled densely in time, with rates, accelerations and torques.

    Attributes:
        t: times (s) from 0 to the duration: uniform, or the time-optimal timing's.
        theta, dtheta, ddtheta: (N, n) rad, rad/s, rad/s².
        tau: (N, n) joint torques (N·m).
        t_connect: connection time t_AB (s), if any.
        timing: the timing's name (:data:`TIMINGS`).
        report: what the time-optimal timing reports (empty for ``uniform``).
    """

    t: FloatArray
    theta: FloatArray
    dtheta: FloatArray
    ddtheta: FloatArray
    tau: FloatArray
    t_connect: float | None = None
    timing: str = "uniform"
    report: dict[str, Any] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Duration (s)."""
        return float(self.t[-1])


def sample_times(t_path: FloatArray, sample_dt: float) -> FloatArray:
    """Uniform output sample times (s, tree timing) of :func:`time_parametrize`."""
    T0 = float(t_path[-1])
    return np.linspace(0.0, T0, max(int(np.ceil(T0 / sample_dt)) + 1, 2))


@dataclass(frozen=True)
class TimingOptions:
    """How a joint path is timed (:func:`time_parametrize`).

    Attributes:
        timing: a name of :data:`TIMINGS`.
        duration: wanted duration (s) of the uniform timing; default the tree's own timing.
        torque_limits: per-joint |u| limits (N·m). Uniform: when given, the shortest duration
            whose torques stay within them (overrides ``duration`` if that one is shorter);
            time-optimal: required, finite.
        velocity_limits: per-joint |θ̇| limits (rad/s, ``inf``: none); uniform: stretched to
            respect them (when they are respected, the timing is as without them).
        sample_dt: output sample spacing (s) in the tree's own timing, before scaling.
    """

    timing: str = "uniform"
    duration: float | None = None
    torque_limits: FloatArray | None = None
    velocity_limits: FloatArray | None = None
    sample_dt: float = 0.0025


def time_parametrize(chaser: ChaserModel, t_path: FloatArray, theta_path: FloatArray,
                     options: TimingOptions | None = None, *, t_connect: float | None = None
                     ) -> TimedTrajectory:
    """Fit a C² spline (at rest at both ends) through the path, time it, compute torques.

    Args:
        chaser: the system.
        t_path: path sample times (s) in the tree's own timing.
        theta_path: (N, n) path samples.
        options: the timing, its limits and the sample spacing (default
            :class:`TimingOptions`: uniform, the tree's own duration, no limits).
        t_connect: connection time in the tree's timing.

    Raises:
        ValueError: an unknown timing, a time-optimal one without torque limits or with a
            duration, or a path TOPP-RA cannot time.
    """
    opts = options or TimingOptions()
    timing = opts.timing
    if timing not in TIMINGS:
        raise ValueError(f"unknown timing {timing!r}; valid: {', '.join(TIMINGS)}")
    spline = CubicSpline(t_path, theta_path, axis=0, bc_type="clamped")
    s = sample_times(t_path, opts.sample_dt)
    theta = spline(s)
    d1 = spline(s, 1)
    d2 = spline(s, 2)
    if timing == "time-optimal" and np.any(d1 != 0.0):
        if opts.torque_limits is None or opts.duration is not None:
            raise ValueError("the time-optimal timing takes torque limits and no duration")
        return _time_optimal(chaser, s, theta, d1, d2, opts, t_connect)
    scale, tau0 = _uniform_scale(chaser, float(t_path[-1]), theta, d1, d2, opts)
    return TimedTrajectory(
        t=s * scale,
        theta=theta,
        dtheta=d1 / scale,
        ddtheta=d2 / scale**2,
        tau=tau0 / scale**2,
        t_connect=None if t_connect is None else t_connect * scale,
        timing=timing,
    )


def _uniform_scale(chaser: ChaserModel, T0: float, theta: FloatArray, d1: FloatArray,
                   d2: FloatArray, opts: TimingOptions) -> tuple[float, FloatArray]:
    """(the uniform stretch c, the torques at the spline's own timing): τ/c², θ̇/c."""
    duration, torque_limits = opts.duration, opts.torque_limits
    velocity_limits = opts.velocity_limits
    tau0 = joint_torques(chaser, theta, d1, d2)
    scale = 1.0 if duration is None else float(duration) / T0
    if torque_limits is not None:
        peak = np.max(np.abs(tau0), axis=0) / np.asarray(torque_limits, dtype=float)
        scale = max(scale if duration is not None else 0.0, float(np.sqrt(np.max(peak))))
        scale = max(scale, 1e-9)
    if velocity_limits is not None:  # rates scale as 1/c: stretched only where exceeded
        scale = max(scale, float(np.max(np.abs(d1) / np.asarray(velocity_limits, dtype=float))))
    return scale, tau0


def _time_optimal(chaser: ChaserModel, s: FloatArray, theta: FloatArray, d1: FloatArray,
                  d2: FloatArray, opts: TimingOptions, t_connect: float | None
                  ) -> TimedTrajectory:
    """The rows θ(s) at the time-optimal timing (derivatives taken in σ = s / T0)."""
    from ffplan.trajectory.time_optimal import time_optimal

    torque_limits, velocity_limits = opts.torque_limits, opts.velocity_limits
    assert torque_limits is not None  # time_parametrize checked it
    T0 = float(s[-1])
    n = theta.shape[1]
    rates = np.full(n, np.inf) if velocity_limits is None else np.asarray(velocity_limits,
                                                                          dtype=float)
    opt = time_optimal(chaser, theta, d1 * T0, d2 * T0**2,
                       np.asarray(torque_limits, dtype=float), rates)
    return TimedTrajectory(
        t=opt.t, theta=theta, dtheta=opt.dtheta, ddtheta=opt.ddtheta, tau=opt.tau,
        t_connect=None if t_connect is None else float(np.interp(t_connect, s, opt.t)),
        timing="time-optimal", report=opt.report(),
    )
