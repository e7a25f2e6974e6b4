"""Why a finished plan fails its scenario, as typed reasons (see :mod:`ffplan.planning.failures`).

The planner's own failures come first in a summary's ``reason``; these are the checks of the
finished trajectory: its timing, the tolerances of the scenario, the clearances of the
continuous motion, the joint limits.
"""

from __future__ import annotations

from dataclasses import dataclass

from ffplan.planning.failures import Failure


@dataclass(frozen=True)
class TimeOptimalFailed(Failure):
    """TOPP-RA could not time the path (it is written at the uniform timing instead)."""

    detail: str

    def __str__(self) -> str:
        return f"the time-optimal timing failed: {self.detail}"


@dataclass(frozen=True)
class TorqueDurationTooLong(Failure):
    """The torque limits stretch the trajectory beyond what ``verify`` simulates."""

    duration_s: float
    max_duration_s: float

    def __str__(self) -> str:
        return (f"the torque limits need a duration of {self.duration_s:.3g} s, beyond the "
                f"{self.max_duration_s:g} s that verify simulates ([trajectory] duration's "
                "bound)")


@dataclass(frozen=True)
class EndEffectorOff(Failure):
    """The replayed end effector ends farther from the goal than the tolerance (eq. 26)."""

    error_m: float
    tolerance_m: float

    def __str__(self) -> str:
        return (f"end-effector error {self.error_m:.4g} m exceeds the tolerance "
                f"{self.tolerance_m} m")


@dataclass(frozen=True)
class AttitudeOff(Failure):
    """The replayed satellite attitude ends farther from the goal than the tolerance."""

    error_deg: float
    tolerance_deg: float

    def __str__(self) -> str:
        return (f"base attitude error {self.error_deg:.4g}° exceeds the tolerance "
                f"{self.tolerance_deg}°")


@dataclass(frozen=True)
class ClearancesNotKept(Failure):
    """The continuous motion is not proven to keep its hard clearances."""

    detail: str

    def __str__(self) -> str:
        return f"the trajectory does not keep its clearances: {self.detail}"


@dataclass(frozen=True)
class JointLimitsLeft(Failure):
    """A sample of the smoothed trajectory is outside the joint limits."""

    def __str__(self) -> str:
        return "the smoothed trajectory leaves the joint limits"


@dataclass(frozen=True)
class TimingLimitsExceeded(Failure):
    """The trajectory exceeds the joint limits its timing keeps (torque, rate)."""

    max_torque_ratio: float | None
    max_joint_velocity_ratio: float | None

    def __str__(self) -> str:
        return ("the trajectory exceeds the joint limits its timing keeps "
                f"(max_torque_ratio {self.max_torque_ratio}, "
                f"max_joint_velocity_ratio {self.max_joint_velocity_ratio})")
