"""From a planned path to a trajectory: smooth, correct the arrival, time-scale, torques.

Algorithm 1 l. 24–26; the path itself comes from the trees (:mod:`ffplan.planning.retrace`).
"""

from ffplan.trajectory.exact_arrival import (
    ArrivalOptions,
    ArrivalResult,
    exact_arrival,
)
from ffplan.trajectory.failures import ArrivalNotConverged
from ffplan.trajectory.smoothing import moving_average
from ffplan.trajectory.timing import TimedTrajectory, TimingOptions, time_parametrize

__all__ = [
    "ArrivalNotConverged",
    "ArrivalOptions",
    "ArrivalResult",
    "TimedTrajectory",
    "TimingOptions",
    "exact_arrival",
    "moving_average",
    "time_parametrize",
]
