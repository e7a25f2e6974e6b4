"""The task every planner and the optimiser take: start, typed goals, tolerances, margins."""

from ffplan.task.goals import (
    BaseAttitudeGoal,
    CaptureGoal,
    CaptureTolerances,
    EndEffectorGoal,
    FrameMotion,
    JointGoal,
    Margins,
    Tolerances,
)
from ffplan.task.task import Task

__all__ = ["BaseAttitudeGoal", "CaptureGoal", "CaptureTolerances", "EndEffectorGoal",
           "FrameMotion", "JointGoal", "Margins", "Task", "Tolerances"]
