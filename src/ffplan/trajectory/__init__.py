"""Retrace, connect, smooth, correct the arrival, time-scale, torques (Alg. 1 l. 19–26)."""

from ffplan.trajectory.exact_arrival import (
    ArrivalOptions,
    ArrivalResult,
    ArrivalTarget,
    exact_arrival,
)
from ffplan.trajectory.retrace import (
    JointPath,
    dense_edges,
    joint_path_from_trees,
    joint_path_one_tree,
)
from ffplan.trajectory.smoothing import moving_average
from ffplan.trajectory.timing import TimedTrajectory, time_parametrize

__all__ = [
    "ArrivalOptions",
    "ArrivalResult",
    "ArrivalTarget",
    "JointPath",
    "TimedTrajectory",
    "dense_edges",
    "exact_arrival",
    "joint_path_from_trees",
    "joint_path_one_tree",
    "moving_average",
    "time_parametrize",
]
