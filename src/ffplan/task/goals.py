"""The typed goals of a task, its tolerances and its margins.

A goal says where the chaser must be at the end of its motion. The arm's goal is either a
:class:`JointGoal` (the joints themselves) or an :class:`EndEffectorGoal` (a position in CS_ine
and optionally a rotation of the end-effector frame, reached through inverse kinematics); the
satellite's goal is a :class:`BaseAttitudeGoal`. An end-effector goal may depend on time: given
a :class:`FrameMotion` (a grasp frame on a moving target) its pose at time t is the motion's;
without one it is the fixed pose it holds. A capture (:class:`CaptureGoal`) is such a goal
reached at a given time, with the grasp frame's velocity matched.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ffplan._types import FloatArray
from ffplan.target import BodyFrame, TargetMotion


class FrameMotion(Protocol):
    """A frame that moves in CS_ine: its pose and its twist at times t (s), batched.

    ``pose(t)`` gives the origins (T, 3) in m and the rotations (T, 3, 3); ``twist(t)`` the
    origin's linear velocity (T, 3) in m/s and the angular velocity (T, 3) in rad/s, both in
    CS_ine.
    """

    def pose(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Origins (T, 3) and rotations (T, 3, 3) at the times t (T,)."""
        ...

    def twist(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Linear (T, 3) and angular (T, 3) velocities at the times t (T,)."""
        ...


@dataclass(frozen=True)
class JointGoal:
    """The arm's goal as joint positions.

    Attributes:
        joints: (n,) rad, in the chaser's joint order.
    """

    joints: FloatArray


@dataclass(frozen=True)
class EndEffectorGoal:
    """The arm's goal as an end-effector pose in CS_ine.

    Attributes:
        position: the end-effector frame's origin (3,), m (planar: z = 0).
        rotation: its rotation (3, 3), or None for a position goal.
        motion: the frame's motion when the goal moves (None: fixed at ``position`` and
            ``rotation``).
    """

    position: FloatArray
    rotation: FloatArray | None = None
    motion: FrameMotion | None = None

    @property
    def moving(self) -> bool:
        """Whether the goal depends on time."""
        return self.motion is not None

    def pose_at(self, t: float) -> tuple[FloatArray, FloatArray | None]:
        """(position (3,), rotation (3, 3) or None) of the goal at time t (s)."""
        if self.motion is None:
            return self.position, self.rotation
        p, R = self.motion.pose(np.array([float(t)]))
        return p[0], R[0]


@dataclass(frozen=True)
class BaseAttitudeGoal:
    """The satellite's attitude at the end, in the state coordinates of its base kind.

    Attributes:
        attitude: a yaw (1,) or a quaternion (4,) (x, y, z, w).
        free: any attitude will do (a capture that leaves it free): ``attitude`` is then a
            nominal one (the inverse kinematics' and the seeds'), and the optimiser aims each
            seed at the attitude its own path leaves.
    """

    attitude: FloatArray
    free: bool = False


@dataclass(frozen=True)
class Tolerances:
    """How close a plan must end to its goals.

    Attributes:
        end_effector_m: the end-effector position error allowed (eq. 26), m.
        attitude_deg: the satellite attitude error allowed (eq. 27), degrees.
    """

    end_effector_m: float
    attitude_deg: float


@dataclass(frozen=True)
class Margins:
    """The distances a plan keeps from the obstacles, beyond contact.

    The hard clearances (every pair's, the obstacles' own) are the scene's
    (:class:`~ffplan.collision.scene.CollisionScene`): the trees, the optimiser and the final
    continuous verdict keep them.

    Attributes:
        desired_m: a distance the steering optimiser pushes the path out to where it can
            (None: no push beyond the hard clearances).
    """

    desired_m: float | None = None


@dataclass(frozen=True)
class CaptureTolerances:
    """How closely the end effector must match the grasp frame at the capture time.

    Attributes:
        position_m: the distance allowed between the end-effector and grasp origins, m.
        velocity_m_s: the relative linear velocity allowed, m/s.
        angular_velocity_deg_s: the relative angular velocity allowed, deg/s (checked when
            the capture matches the attitude).
        attitude_deg: the angle allowed between the end-effector and grasp frames, deg
            (checked when the capture matches the attitude).
    """

    position_m: float = 0.001
    velocity_m_s: float = 0.001
    angular_velocity_deg_s: float = 0.05
    attitude_deg: float = 0.05


@dataclass(frozen=True)
class CaptureGoal:
    """Meet a grasp frame fixed in a moving target at time t_c, with matched velocity.

    The arm's goal of the task is then the :class:`EndEffectorGoal` of the grasp frame's pose
    at t_c (its ``motion`` the grasp frame); this adds what a capture asks beyond the pose.

    Attributes:
        motion: the target's motion (CS_ine).
        grasp: the grasp frame, fixed in the target.
        t_c: the capture time, s from the start of the motion.
        match_attitude: the end-effector frame must coincide with the grasp frame's attitude
            and match its angular velocity (else its position and linear velocity only).
        tolerances: what counts as matched.
        mass_kg: the target's mass (the momentum it transfers at capture), or None.
        inertia_kgm2: the target's inertia about its CoM in its body frame (3, 3), kg·m², or
            None (no angular momentum is reported); a planar target's moment is about z.
        motion_start_s: when the chaser leaves its start (s; it rests before), or None: the
            planner's rule (:func:`ffplan.optimize.capture.capture_timing`).
    """

    motion: TargetMotion
    grasp: BodyFrame
    t_c: float
    match_attitude: bool
    tolerances: CaptureTolerances
    mass_kg: float | None = None
    inertia_kgm2: FloatArray | None = None
    motion_start_s: float | None = None

    @property
    def still(self) -> bool:
        """The target does not move: the capture is a point-to-point task ending at rest at t_c."""
        return self.motion.still
