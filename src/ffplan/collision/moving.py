"""Obstacles fixed in the moving target: where they are at time t, and how fast they can move.

An obstacle with ``on_target`` gives its centre and rotation in the target's body frame (origin
at the target's CoM). At time t it sits at pose(t)·placement_body in CS_ine, where pose(t) =
(R(t), p(t)) is the target's motion (:class:`ffplan.target.TargetMotion`). Its geometry objects
hang on the universe joint, so setting their placements is all it takes to move them; the
copies of a scene's geometry model (:class:`~ffplan.collision.distance.PairDistances`, the
optimiser's clearance model) keep the order of the geometry objects, so the same ids apply.

**Speed bound.** A point x of an obstacle, at x_b in the body frame, moves at
ẋ = v + ω(t) × R(t)·x_b, so |ẋ| ≤ |v| + |ω(t)|·|x_b| ≤ |v| + ω_max·ρ, where ρ bounds |x_b| over
the points of every obstacle on the target: the distance from the target's CoM to the centre
of a geometry's local bounding box plus the box's half diagonal (for a cylinder, that of its
circumscribed prism too, the shape the distance queries see). ω_max bounds |ω(t)| = |ω_b(t)|:

* without an inertia tensor the spin is constant: ω_max = |ω0|;
* with one, the motion is torque free, so its kinetic energy 2E = ω_bᵀ·I·ω_b is constant, and
  2E ≥ I_min·|ω_b|² (I_min the smallest principal moment): ω_max = √(2E / I_min), taken at
  t = 0. (The other invariant, |I·ω_b| ≥ I_min·|ω_b|, gives |L|/I_min, never smaller:
  2E·I_min = Σ I_min·I_i·ω_i² ≤ Σ I_i²·ω_i² = |L|² in principal axes.)

The tumble is integrated (:mod:`ffplan.target.tumble`, RK4), so the attitude the obstacles
are placed by is not the exact motion: on the triaxial tumble of tests/collision/test_moving.py
(120 s) its kinetic energy drifts by 2.9e-13 relative and the rate of its attitude (finite
differences over 0.1 ms) follows |ω_b| to 7.4e-11 relative. The bound is widened by
``SPEED_SLACK`` (relative) to cover such errors. Between two times t0 and t1 no point of the
obstacles moves farther than ``speed_bound_m_s``·|t1 − t0| (the length of its path).
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin

from ffplan._types import BoolArray, FloatArray, IntArray
from ffplan.collision.distance import circumscribed_prism
from ffplan.target import TargetMotion

#: relative widening of the speed bound (the integrated tumble's drift; module docstring)
SPEED_SLACK = 1e-6


class MovingObstacles:
    """The geometry objects of a scene that move with the target.

    Args:
        motion: the target's motion.
        geometry_ids: (M,) ids of the obstacles' geometry objects in the scene's geometry
            model (and in its copies).
        placements_body: the M placements in the target's body frame.
        pair_moving: (P,) whether each collision pair of the scene has a moving obstacle.
        radius_m: the largest distance (m) of any of their points from the target's CoM.

    Attributes:
        speed_bound_m_s: an upper bound (m/s) on the speed of every point of these obstacles
            at every t ≥ 0 (module docstring).
    """

    def __init__(self, motion: TargetMotion, geometry_ids: IntArray,
                 placements_body: list[pin.SE3], pair_moving: BoolArray,
                 radius_m: float) -> None:
        self.motion = motion
        self.geometry_ids = np.asarray(geometry_ids, dtype=int)
        self.placements_body = list(placements_body)
        self.pair_moving = np.asarray(pair_moving, dtype=bool)
        self.radius_m = float(radius_m)
        self.omega_max_rad_s = _omega_max(motion)
        self.speed_bound_m_s = (float(np.linalg.norm(motion.v))
                                + self.omega_max_rad_s * self.radius_m) * (1.0 + SPEED_SLACK)

    @classmethod
    def in_geometry(cls, motion: TargetMotion, geometry_model: pin.GeometryModel,
                    geometry_ids: list[int], placements_body: list[pin.SE3],
                    pair_moving: BoolArray) -> MovingObstacles:
        """The moving obstacles of a geometry model, their radius measured on their shapes."""
        radius = max((_radius(geometry_model.geometryObjects[g].geometry, M)
                      for g, M in zip(geometry_ids, placements_body, strict=True)), default=0.0)
        return cls(motion, np.array(geometry_ids, dtype=int), placements_body, pair_moving,
                   radius)

    def world_placements(self, t: float) -> list[pin.SE3]:
        """The obstacles' placements in CS_ine at time t (s)."""
        p, R = self.motion.pose(t)
        return self._placed(p[0], R[0])

    def place(self, geometry_model: pin.GeometryModel, t: float) -> None:
        """Set the placements of the moving geometry objects to their pose at time t (s)."""
        p, R = self.motion.pose(t)
        self.place_at(geometry_model, p[0], R[0])

    def place_at(self, geometry_model: pin.GeometryModel, p: FloatArray, R: FloatArray) -> None:
        """Set the placements for the target at CoM position p (3,) and attitude R (3, 3)."""
        objs = geometry_model.geometryObjects
        for g, M in zip(self.geometry_ids.tolist(), self._placed(p, R), strict=True):
            objs[g].placement = M

    def _placed(self, p: FloatArray, R: FloatArray) -> list[pin.SE3]:
        pose = pin.SE3(np.asarray(R, dtype=float), np.asarray(p, dtype=float))
        return [pose * M for M in self.placements_body]

    def point_velocity(self, points: FloatArray, t: FloatArray) -> FloatArray:
        """(m, 3) velocity (m/s, CS_ine) of points (m, 3) fixed in the target at times t (m,)."""
        p, _, v, omega = self.motion.pose_and_twist(np.asarray(t, dtype=float))
        return np.asarray(v + np.cross(omega, np.asarray(points, dtype=float) - p))


def _omega_max(motion: TargetMotion) -> float:
    """An upper bound (rad/s) of |ω(t)| over t ≥ 0, exact motion (module docstring)."""
    if motion.inertia is None:
        return float(np.linalg.norm(motion.omega0))
    omega_b = motion.R0.T @ motion.omega0
    energy2 = float(omega_b @ motion.inertia @ omega_b)  # 2E (kg·m²/s²)
    return math.sqrt(energy2 / float(np.linalg.eigvalsh(motion.inertia)[0]))


def _radius(geometry: coal.CollisionGeometry, placement: pin.SE3) -> float:
    """The largest distance (m) from the body frame's origin of a shape placed there.

    A cylinder counts as its circumscribed prism too (the distance queries' shape).
    """
    shapes = [geometry]
    if isinstance(geometry, coal.Cylinder):
        shapes.append(circumscribed_prism(geometry))
    out = 0.0
    for g in shapes:
        g.computeLocalAABB()
        centre = placement.act(np.asarray(g.aabb_center, dtype=float))
        out = max(out, float(np.linalg.norm(centre)) + float(g.aabb_radius))
    return out
