"""Chaser models: loading URDF with a floating root, composing satellite + arm."""

from ffplan.robot.bundled import BUNDLED_MODELS, example_robot_data_dir, models_dir
from ffplan.robot.chaser import ChaserModel, load_chaser, set_base_inertia

__all__ = [
    "BUNDLED_MODELS",
    "ChaserModel",
    "example_robot_data_dir",
    "load_chaser",
    "models_dir",
    "set_base_inertia",
]
