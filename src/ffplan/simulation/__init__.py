"""Forward simulation and verification (eq. 26–27)."""

from ffplan.simulation.forward import (
    ForwardResult,
    TorqueReference,
    TrackingOptions,
    simulate_torques,
)
from ffplan.simulation.replay import ReplayResult, integrate_attitude, replay_joint_path

__all__ = [
    "ForwardResult",
    "ReplayResult",
    "TorqueReference",
    "TrackingOptions",
    "integrate_attitude",
    "replay_joint_path",
    "simulate_torques",
]
