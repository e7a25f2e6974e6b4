"""``[target]``: a moving target to capture, and the capture's keys of the other sections.

The target is a free body: its pose at t = 0 in CS_ine, its angular velocity (in CS_ine), an
optional inertia tensor (3D: torque-free tumbling by Euler's equations; without one, a
constant spin about a fixed axis), a constant drift, and a grasp frame fixed in it
(:mod:`ffplan.target`). A capture also needs ``[goal] capture_time`` and may set the
``[tolerance] capture_*`` keys; obstacles with ``on = "target"`` move with it. Planar
scenarios give positions and velocities of 2 values and one angle about z.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ffplan._types import FloatArray
from ffplan.bases import BaseKind
from ffplan.collision.obstacles import Obstacle
from ffplan.errors import OptionError
from ffplan.scenario.fields import BOUNDS, MAX_ANGLE_RAD, FieldReader, read_moments
from ffplan.target import TargetMotion
from ffplan.target.tumble import MAX_STEPS, STEP_RAD, Tumble
from ffplan.task import CaptureGoal, CaptureTolerances

TARGET_KEYS = ("position", "attitude", "angular_velocity", "velocity", "mass", "inertia",
               "grasp_position", "grasp_attitude")
#: the ``[tolerance]`` keys of a capture and the :class:`CaptureTolerances` field each sets
CAPTURE_TOLERANCE_KEYS = {"capture_position": "position_m", "capture_velocity": "velocity_m_s",
                          "capture_angular_velocity": "angular_velocity_deg_s",
                          "capture_attitude": "attitude_deg"}
#: the ``[goal]`` keys the grasp frame replaces
_GOAL_KEYS = ("end_effector", "end_effector_attitude", "joints")


@dataclass(frozen=True)
class TargetSettings:
    """The ``[target]`` section, typed: values as the file gives them (interface form).

    Attributes:
        kind: the chaser's base kind, which says how many values each key has.
        position_m: the target's CoM at t = 0 in CS_ine (planar 2, 3D 3 values), m.
        attitude: its body frame's attitude at t = 0 (planar ``[yaw]``, 3D ZYX), rad.
        angular_velocity_rad_s: its angular velocity at t = 0 in CS_ine (planar ``[ω_z]``,
            3D 3 values), rad/s.
        velocity_m_s: its CoM's constant velocity in CS_ine, m/s.
        mass_kg: its mass (the momentum report at capture), or None.
        inertia_kgm2: its inertia tensor about the CoM in the body frame (3, 3), kg·m², or
            None (a constant spin); a planar target's is diag(1, 1, I_zz) (it spins at its
            constant rate; the moment is for the momentum report).
        grasp_position_m: the grasp frame's origin in the body frame, m.
        grasp_attitude: the grasp frame's attitude in the body frame (rad, as ``attitude``),
            or None: the end effector's attitude is free at the capture.
    """

    kind: BaseKind
    position_m: FloatArray
    attitude: FloatArray
    angular_velocity_rad_s: FloatArray
    velocity_m_s: FloatArray
    grasp_position_m: FloatArray
    mass_kg: float | None = None
    inertia_kgm2: FloatArray | None = None
    grasp_attitude: FloatArray | None = None

    def _rotation(self, attitude: FloatArray) -> FloatArray:
        kind = self.kind
        return np.asarray(kind.matrix(kind.io.from_interface(attitude)), dtype=float)

    def motion(self) -> TargetMotion:
        """The target's motion in CS_ine (a new one each call; every call the same motion)."""
        omega = self.angular_velocity_rad_s
        omega0 = np.array([0.0, 0.0, omega[0]]) if omega.size == 1 else omega
        tumbles = self.inertia_kgm2 is not None and omega.size == 3  # planar: a constant spin
        return TargetMotion(_padded(self.position_m), self._rotation(self.attitude), omega0,
                            inertia=self.inertia_kgm2 if tumbles else None,
                            v=_padded(self.velocity_m_s))

    def grasp_transform(self) -> FloatArray:
        """The grasp frame's pose in the target's body frame (4, 4)."""
        T = np.eye(4)
        T[:3, 3] = _padded(self.grasp_position_m)
        if self.grasp_attitude is not None:
            T[:3, :3] = self._rotation(self.grasp_attitude)
        return T

    def capture(self, motion: TargetMotion, t_c: float, tolerances: CaptureTolerances
                ) -> CaptureGoal:
        """The capture of the grasp frame of ``motion`` at t_c (s)."""
        return CaptureGoal(motion=motion, grasp=motion.frame(self.grasp_transform()), t_c=t_c,
                           match_attitude=self.grasp_attitude is not None,
                           tolerances=tolerances, mass_kg=self.mass_kg,
                           inertia_kgm2=self.inertia_kgm2)

    def table(self) -> dict[str, Any]:
        """The ``[target]`` table of these settings (the inverse of :func:`read_target`)."""
        out: dict[str, Any] = {key: _floats(getattr(self, name)) for key, name in (
            ("position", "position_m"), ("attitude", "attitude"),
            ("angular_velocity", "angular_velocity_rad_s"), ("velocity", "velocity_m_s"),
            ("grasp_position", "grasp_position_m"))}
        if self.grasp_attitude is not None:
            out["grasp_attitude"] = _floats(self.grasp_attitude)
        if self.mass_kg is not None:
            out["mass"] = self.mass_kg
        if self.inertia_kgm2 is not None:
            planar = self.angular_velocity_rad_s.size == 1  # about z: one moment
            out["inertia"] = float(self.inertia_kgm2[2, 2]) if planar \
                else [_floats(row) for row in self.inertia_kgm2]
        return out


def _padded(values: FloatArray) -> FloatArray:
    out = np.zeros(3)
    out[: values.size] = values
    return out


def _floats(values: Any) -> list[float]:
    return [float(x) for x in values]


@dataclass(frozen=True)
class CaptureSettings:
    """What a scenario file says of a capture: ``[target]``, the time and the tolerances."""

    target: TargetSettings | None = None
    capture_time_s: float | None = None
    tolerances: CaptureTolerances | None = None
    window_s: tuple[float, float] | None = None


def read_capture(r: FieldReader, kind: BaseKind, obstacles: list[Obstacle]) -> CaptureSettings:
    """``[target]``, ``[goal] capture_time`` and ``[tolerance] capture_*``, checked together.

    Raises:
        ScenarioError: a bad value, or keys that need (or cannot have) a ``[target]``.
    """
    goal, tolerance = r.table("goal"), r.table("tolerance")
    t_c = r.number(goal, "goal", "capture_time", None, bound=BOUNDS["[goal] capture_time"])
    window = _window(r, goal)
    if "target" not in r.data:
        if window is not None:
            raise r.fail("[goal] capture_window", "needs a [target] (the moving target to "
                         "capture)")
        _refuse_without_target(r, t_c, tolerance, obstacles)
        return CaptureSettings()
    target = read_target(r, kind)
    if t_c is not None and window is not None:
        raise r.fail("[goal] capture_window", "not with [goal] capture_time: give the time, "
                     "or the window the planner chooses it in")
    if window is not None:
        t_c = window[1]  # the latest candidate bounds the checks below; the first is window[0]
    if t_c is None:
        raise r.fail("[goal] capture_time", "missing (required with [target]: the time of "
                     "the capture, s, or [goal] capture_window)")
    for key in _GOAL_KEYS:
        if key in goal:
            raise r.fail(f"[goal] {key}", "not with [target]: the target's grasp frame is "
                         "the end effector's goal")
    _refuse_with_target(r)
    turn = float(np.linalg.norm(target.angular_velocity_rad_s)) * t_c
    if turn > MAX_ANGLE_RAD:
        raise r.fail("[target] angular_velocity", f"the target turns {turn:.4g} rad by "
                     f"[goal] capture_time; at most {MAX_ANGLE_RAD:g} rad (larger angles "
                     "lose the precision of sin and cos)")
    _check_tumble(r, target.motion(), t_c)
    values = {name: r.number(tolerance, "tolerance", key, getattr(CaptureTolerances, name),
                             bound=BOUNDS[f"[tolerance] {key}"])
              for key, name in CAPTURE_TOLERANCE_KEYS.items()}
    first = t_c if window is None else window[0]
    return CaptureSettings(target, first, CaptureTolerances(**values), window)


def _window(r: FieldReader, goal: dict[str, Any]) -> tuple[float, float] | None:
    """``[goal] capture_window = [earliest, latest]`` (s), or None."""
    w = r.vector(goal, "goal", "capture_window", 2)
    if w is None:
        return None
    bound = BOUNDS["[goal] capture_time"]
    try:
        lo, hi = (float(bound.accept(float(x))) for x in w)
    except ValueError as err:
        raise r.fail("[goal] capture_window", str(err)) from None
    if not lo < hi:
        raise r.fail("[goal] capture_window", f"expected [earliest, latest] with earliest < "
                     f"latest, got {[float(x) for x in w]}")
    return lo, hi


def _check_tumble(r: FieldReader, motion: TargetMotion, t_c: float) -> None:
    """A tumble is integrated in steps that turn the body rate by at most 0.01 rad."""
    if motion.inertia is None:
        return
    h = Tumble(motion.inertia, motion.R0.T @ motion.omega0).h
    if t_c / h > MAX_STEPS:
        raise r.fail("[target] inertia", f"the tumble to [goal] capture_time takes "
                     f"{t_c / h:.3g} integration steps of {h:.3g} s (its smallest principal "
                     f"moment lets the body rate reach {STEP_RAD / h:.3g} rad/s); at most "
                     f"{MAX_STEPS}")


def _refuse_without_target(r: FieldReader, t_c: float | None, tolerance: dict[str, Any],
                           obstacles: list[Obstacle]) -> None:
    if t_c is not None:
        raise r.fail("[goal] capture_time", "needs a [target] (the moving target to capture)")
    for key in CAPTURE_TOLERANCE_KEYS:
        if key in tolerance:
            raise r.fail(f"[tolerance] {key}", "needs a [target] (the moving target to "
                         "capture)")
    for k, ob in enumerate(obstacles):
        if ob.on_target:
            raise r.fail(f"[obstacles #{k + 1}] on", "\"target\" needs a [target] section "
                         "(the moving target the obstacle belongs to)")


def _refuse_with_target(r: FieldReader) -> None:
    """Keys a capture sets itself: the end effector's tolerance, the duration, the timing."""
    if "end_effector" in r.table("tolerance"):
        raise r.fail("[tolerance] end_effector", "not with [target]: the end effector's "
                     "tolerance at the capture is [tolerance] capture_position")
    trajectory = r.table("trajectory")
    if "duration" in trajectory:
        raise r.fail("[trajectory] duration", "not with [target]: the motion ends at "
                     "[goal] capture_time")
    if trajectory.get("timing", "uniform") != "uniform":
        raise r.fail("[trajectory] timing", "a capture is timed to meet the target at "
                     "[goal] capture_time; only timing = \"uniform\"")


def read_target(r: FieldReader, kind: BaseKind) -> TargetSettings:
    """``[target]``: the target's pose and twist at t = 0, mass, inertia and grasp frame."""
    table = r.table("target")
    dim, n_att = kind.workspace_dim, kind.io.n_interface
    planar = kind.io.in_plane

    def vector(key: str, length: int, **kw: Any) -> FloatArray | None:
        return r.vector(table, "target", key, length, **kw)

    position = vector("position", dim, required=True)
    grasp = vector("grasp_position", dim, required=True)
    omega = vector("angular_velocity", 1 if planar else 3, required=True)
    assert position is not None and grasp is not None and omega is not None
    attitude = vector("attitude", n_att, angles=True)
    velocity = vector("velocity", dim)
    settings = TargetSettings(
        kind=kind, position_m=position,
        attitude=np.zeros(n_att) if attitude is None else attitude,
        angular_velocity_rad_s=omega,
        velocity_m_s=np.zeros(dim) if velocity is None else velocity,
        grasp_position_m=grasp,
        mass_kg=r.number(table, "target", "mass", None, bound=BOUNDS["[target] mass"]),
        inertia_kgm2=_inertia(r, table.get("inertia"), planar),
        grasp_attitude=vector("grasp_attitude", n_att, angles=True))
    try:  # the motion checks the inertia is one a rigid body has
        settings.motion()
    except OptionError as err:
        raise r.fail(f"[target] {err.field}", err.message) from err
    return settings


def _inertia(r: FieldReader, value: Any, planar: bool) -> FloatArray | None:
    """``[target] inertia``: 3 principal moments or a 3×3 tensor (kg·m²); planar: I_zz.

    A planar target's is one number, its moment about z (kept as diag(1, 1, I_zz)): it spins
    about z at its constant rate, and the moment gives the momentum report at capture.
    """
    if value is None:
        return None
    if planar and not _is_number(value):
        raise r.fail("[target] inertia", "a planar target's inertia is one number, its moment "
                     f"about z (kg·m²; it spins about z at its constant rate), got {value!r}")
    return read_moments(r, "[target] inertia", value, "one number (I_zz)" if planar else
                        "3 numbers [Ixx, Iyy, Izz] or a 3×3 list", scalar_about_z=planar)


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)
