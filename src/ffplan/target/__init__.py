"""The motion of a free (tumbling) target body and of the frames fixed in it.

:class:`TargetMotion`: torque-free rotation by Euler's equations (a constant spin without an
inertia tensor), constant drift of the CoM, poses and twists in CS_ine; :class:`BodyFrame`: a
frame fixed in the target (a grasp frame, an obstacle that moves with it).
"""

from ffplan.target.motion import BodyFrame, TargetMotion

__all__ = ["BodyFrame", "TargetMotion"]
