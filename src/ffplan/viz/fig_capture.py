"""Figs. 19–20 of a capture run: the end effector against the moving grasp frame over time.

Fig. 19: the end-effector position (trajectory.csv) and the grasp frame's origin, per axis of
CS_ine. Fig. 20: the relative distance |p_ee − p_g|, the relative linear speed |v_ee − v_g|
and, when the capture matches the attitude, the angle between the two frames |log(R_gᵀ·R_ee)|
and the relative angular speed |ω_ee − ω_g|, on log scales, with the capture time t_c and the
capture tolerances marked. Planar runs take the
norms over X, Y (and ω about z), as summary.json's ``capture`` block does.

The end effector's twist is Pinocchio's frame velocity (``pin.getFrameVelocity``, in
LOCAL_WORLD_ALIGNED) at each row's configuration, with the row's joint rates θ̇ and the
satellite's zero-momentum velocity (``BatchKinematics.momentum_map``, eq. 19 and zero angular
momentum: the map summary.json's capture block uses), not finite differences of the
positions. The grasp frame's pose and twist are those of the run's target motion
(``RunData.capture``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ffplan._types import FloatArray
from ffplan.robot.kinematics import BatchKinematics
from ffplan.task import CaptureGoal
from ffplan.viz.plotting import AXIS_NAMES, PATH_COLOR, mark_time, new_figure
from ffplan.viz.run_data import RunData

EE_COLOR = "#1f77b4"
TOLERANCE_COLOR = "#d62728"


@dataclass(frozen=True)
class RelativeMotion:
    """The end effector against the grasp frame at the rows of a capture run (CS_ine).

    Attributes:
        t: (N,) row times (s).
        t_c: the capture time (s).
        ee_position, grasp_position: (N, 3) the end effector's and the grasp frame's origins (m).
        distance_m: (N,) |p_ee − p_g| over the workspace axes (m).
        speed_m_s: (N,) |v_ee − v_g| over the workspace axes (m/s).
        attitude_deg: (N,) the angle between the end-effector and grasp frames (deg).
        angular_speed_deg_s: (N,) |ω_ee − ω_g| about the axes the base kind turns about
            (deg/s).
        match_attitude: whether the capture matches the attitude (and so the angular rate).
    """

    t: FloatArray
    t_c: float
    ee_position: FloatArray
    grasp_position: FloatArray
    distance_m: FloatArray
    speed_m_s: FloatArray
    attitude_deg: FloatArray
    angular_speed_deg_s: FloatArray
    match_attitude: bool


def end_effector_motion(run: RunData) -> tuple[FloatArray, FloatArray]:
    """The end effector's twist [v (m/s); ω (rad/s)] (N, 6) and rotation (N, 3, 3) in CS_ine.

    At every row; the satellite moves with zero momentum: its velocity is the zero-momentum
    map's times θ̇.
    """
    chaser = run.chaser
    kind = chaser.kind
    model, data = chaser.model, chaser.model.createData()
    A = BatchKinematics(model, kind).momentum_map(run.theta)[:, kind.layout.momentum_rows]
    v = np.concatenate([np.einsum("bij,bj->bi", A, run.dtheta), run.dtheta], axis=1)
    out, rotation = np.empty((run.t.size, 6)), np.empty((run.t.size, 3, 3))
    fid = chaser.ee_frame_id
    for i, q in enumerate(run.configurations()):
        pin.forwardKinematics(model, data, q, v[i])
        twist = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        out[i, :3], out[i, 3:] = twist.linear, twist.angular
        rotation[i] = pin.updateFramePlacement(model, data, fid).rotation
    return out, rotation


def relative_motion(run: RunData, capture: CaptureGoal) -> RelativeMotion:
    """The end effector against the grasp frame of ``capture`` at every row of the run."""
    twist, R_ee = end_effector_motion(run)
    p_g, R_g = capture.grasp.pose(run.t)
    v_g, w_g = capture.grasp.twist(run.t)
    dim, axes = run.dim, run.kind.rotation_axes
    return RelativeMotion(
        t=run.t, t_c=capture.t_c, ee_position=run.ee_position, grasp_position=p_g,
        distance_m=np.linalg.norm((run.ee_position - p_g)[:, :dim], axis=1),
        speed_m_s=np.linalg.norm((twist[:, :3] - v_g)[:, :dim], axis=1),
        attitude_deg=np.rad2deg([np.linalg.norm(pin.log3(Rg.T @ Re))
                                 for Rg, Re in zip(R_g, R_ee, strict=True)]),
        angular_speed_deg_s=np.rad2deg(np.linalg.norm((twist[:, 3:] - w_g)[:, axes], axis=1)),
        match_attitude=capture.match_attitude)


def capture_position_figure(run: RunData, rel: RelativeMotion) -> Figure:
    """Fig. 19: the end-effector position and the grasp frame's origin over time, per axis."""
    fig = new_figure(4.5 * run.dim, 3.8)
    for a in range(run.dim):
        ax = fig.add_subplot(1, run.dim, a + 1)
        ax.plot(rel.t, rel.ee_position[:, a], color=EE_COLOR, label="end effector")
        ax.plot(rel.t, rel.grasp_position[:, a], color=PATH_COLOR, linestyle="--",
                label="grasp frame")
        mark_time(ax, rel.t_c, "$t_c$")
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"{AXIS_NAMES[a]} (m)")
        ax.grid(True, alpha=0.3)
        if a == 0:
            ax.legend(fontsize="small")
    fig.suptitle("Fig. 19: end effector and grasp frame (CS_ine)")
    return fig


def capture_relative_figure(run: RunData, rel: RelativeMotion, capture: CaptureGoal
                            ) -> Figure:
    """Fig. 20: relative distance and speed (attitude, angular speed), the tolerances.

    Top row over time (log scale when the values span decades), t_c marked; bottom row the
    final approach against the time left, t_c − t, on log–log axes (a value that falls as
    (t_c − t)^k is a line of slope k there).
    """
    tol = capture.tolerances
    panels = [(rel.distance_m, r"$|p_{ee} - p_g|$", "m", "relative distance", tol.position_m),
              (rel.speed_m_s, r"$|v_{ee} - v_g|$", "m/s", "relative linear speed",
               tol.velocity_m_s)]
    if rel.match_attitude:
        panels += [(rel.attitude_deg, r"$|\log(R_g^T R_{ee})|$", "deg", "relative attitude",
                    tol.attitude_deg),
                   (rel.angular_speed_deg_s, r"$|\omega_{ee} - \omega_g|$", "deg/s",
                    "relative angular speed", tol.angular_velocity_deg_s)]
    fig = new_figure(4.5 * len(panels), 7.2)
    left = rel.t_c - rel.t
    before = left > 0.0
    for k, (values, symbol, unit, title, limit) in enumerate(panels):
        ax = fig.add_subplot(2, len(panels), k + 1)
        ax.plot(rel.t, values, color=EE_COLOR, label=title)
        _log_axis(ax, values)
        mark_time(ax, rel.t_c, "$t_c$")
        ax.set_xlabel("t (s)")
        ax.set_title(f"{title}: {float(values[-1]):.3g} {unit} at the end", fontsize="medium")
        late = fig.add_subplot(2, len(panels), len(panels) + k + 1)
        late.loglog(left[before], values[before], color=EE_COLOR, label=title)
        late.set_xlabel(r"$t_c - t$ (s)")
        late.set_title("final approach", fontsize="medium")
        for a in (ax, late):
            a.axhline(limit, color=TOLERANCE_COLOR, linestyle=":", linewidth=1.0,
                      label="capture tolerance")
            a.set_ylabel(f"{symbol} ({unit})")
            a.grid(True, which="both", alpha=0.3)
        if k == 0:
            ax.legend(fontsize="small")
    fig.suptitle("Fig. 20: end effector relative to the grasp frame")
    return fig


def _log_axis(ax: Axes, values: FloatArray) -> None:
    """A log y axis when the values span decades (zeros are left out of the plot)."""
    positive = values[values > 0.0]
    if positive.size and positive.max() > 100.0 * positive.min():
        ax.set_yscale("log")
