"""Retrace, connect, smooth, time-scale and compute torques (Alg. 1 l. 19–26)."""

from ffplan.trajectory.retrace import (
    JointPath,
    dense_edges,
    joint_path_from_trees,
    joint_path_one_tree,
)
from ffplan.trajectory.smoothing import moving_average
from ffplan.trajectory.timing import TimedTrajectory, time_parametrize

__all__ = [
    "JointPath",
    "TimedTrajectory",
    "dense_edges",
    "joint_path_from_trees",
    "joint_path_one_tree",
    "moving_average",
    "time_parametrize",
]
