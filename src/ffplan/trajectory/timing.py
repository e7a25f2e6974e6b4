"""Time parametrisation of a joint path and its torques (Alg. 1 l. 26, eq. 13).

With zero momentum the base attitude depends only on the geometric joint path, so the duration
can be chosen freely (section 4). With no gravity, uniform time scaling by a factor c scales
every torque exactly by 1/c², which gives the shortest duration within torque limits directly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from ffplan._types import FloatArray
from ffplan.dynamics.inverse import joint_torques
from ffplan.robot.chaser import ChaserModel


@dataclass(frozen=True)
class TimedTrajectory:
    """Joint trajectory sampled densely in time, with rates, accelerations and torques.

    Attributes:
        t: times (s), uniform, from 0 to the duration.
        theta, dtheta, ddtheta: (N, n) rad, rad/s, rad/s².
        tau: (N, n) joint torques (N·m).
        t_connect: connection time t_AB (s), if any.
    """

    t: FloatArray
    theta: FloatArray
    dtheta: FloatArray
    ddtheta: FloatArray
    tau: FloatArray
    t_connect: float | None = None

    @property
    def duration(self) -> float:
        """Duration (s)."""
        return float(self.t[-1])


def sample_times(t_path: FloatArray, sample_dt: float) -> FloatArray:
    """Uniform output sample times (s, tree timing) of :func:`time_parametrize`."""
    T0 = float(t_path[-1])
    return np.linspace(0.0, T0, max(int(np.ceil(T0 / sample_dt)) + 1, 2))


def time_parametrize(
    chaser: ChaserModel,
    t_path: FloatArray,
    theta_path: FloatArray,
    *,
    duration: float | None = None,
    torque_limits: FloatArray | None = None,
    sample_dt: float = 0.0025,
    t_connect: float | None = None,
) -> TimedTrajectory:
    """Fit a C² spline (at rest at both ends) through the path, scale time, compute torques.

    Args:
        chaser: the system.
        t_path: path sample times (s) in the tree's own timing.
        theta_path: (N, n) path samples.
        duration: wanted duration (s); default the tree's own timing.
        torque_limits: per-joint |u| limits (N·m); when given, the shortest duration whose
            torques stay within them (overrides ``duration`` if that one is shorter).
        sample_dt: output sample spacing (s) in the tree's own timing, before scaling.
        t_connect: connection time in the tree's timing.
    """
    spline = CubicSpline(t_path, theta_path, axis=0, bc_type="clamped")
    T0 = float(t_path[-1])
    s = sample_times(t_path, sample_dt)
    theta = spline(s)
    d1 = spline(s, 1)
    d2 = spline(s, 2)
    tau0 = joint_torques(chaser, theta, d1, d2)
    scale = 1.0 if duration is None else float(duration) / T0
    if torque_limits is not None:
        peak = np.max(np.abs(tau0), axis=0) / np.asarray(torque_limits, dtype=float)
        scale = max(scale if duration is not None else 0.0, float(np.sqrt(np.max(peak))))
        scale = max(scale, 1e-9)
    t = s * scale
    return TimedTrajectory(
        t=t,
        theta=theta,
        dtheta=d1 / scale,
        ddtheta=d2 / scale**2,
        tau=tau0 / scale**2,
        t_connect=None if t_connect is None else t_connect * scale,
    )
