"""Forward simulation and verification (eq. 26–27)."""

from ffplan.simulation.forward import ForwardResult, simulate_torques
from ffplan.simulation.replay import ReplayResult, integrate_attitude, replay_joint_path

__all__ = [
    "ForwardResult",
    "ReplayResult",
    "integrate_attitude",
    "replay_joint_path",
    "simulate_torques",
]
