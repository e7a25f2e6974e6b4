"""Collision checking: coal geometry (default) and the paper's point method (Algorithm 3)."""

from ffplan.collision.obstacles import PLANAR_PRISM_HEIGHT, SHAPES, Obstacle
from ffplan.collision.scene import CollisionOptions, CollisionScene, base_pose

__all__ = [
    "PLANAR_PRISM_HEIGHT",
    "SHAPES",
    "CollisionOptions",
    "CollisionScene",
    "Obstacle",
    "base_pose",
]
