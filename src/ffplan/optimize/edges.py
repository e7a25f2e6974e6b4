"""The chaser's motion validator: straight joint edges checked at the base poses they imply.

With zero momentum the base attitude along a joint path depends on the path, so the state an
edge carries (:class:`ffplan.planning.roles.MotionValidator`) is the base attitude: an edge is
checked with coal at the base poses its own attitudes place the chaser at, on joint steps no
larger than ``edge_step`` (rad), and it ends at the attitude it leads to. The kinematic
RRT-Connect (:func:`ffplan.planning.rrt_connect.rrt_connect`) and the cyclic seeds
(:mod:`.loops`) grow their joint trees with it.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.collision.scene import CollisionScene
from ffplan.planning.rrt_connect import CarryTree
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import attitude_along, place_along


class JointTree(CarryTree):
    """A tree in joint space whose vertices carry the attitude their tree path leads to."""

    @property
    def theta(self) -> FloatArray:
        """Vertex joints (size, n), rad."""
        return self.points

    @property
    def att(self) -> list[FloatArray]:
        """Vertex attitudes: yaw (1,) or quaternion (4,)."""
        return self.carried


class EdgeChecker:
    """Collision of straight joint edges at the base poses their attitudes imply."""

    def __init__(self, chaser: ChaserModel, scene: CollisionScene, r_cm: FloatArray,
                 edge_step: float) -> None:
        self.chaser, self.scene, self.r_cm = chaser, scene, r_cm
        self.kind = chaser.kind
        self.kin = BatchKinematics(chaser.model, chaser.kind)
        self.edge_step = edge_step
        self.lo, self.hi = chaser.lower_limits, chaser.upper_limits
        self.checks = 0

    def collides(self, q: FloatArray) -> FloatArray:
        """Collision (with the planning margin) of a few configurations, on one thread.

        Edges are short batches: a thread pool costs more than it saves on them.
        """
        scene = self.scene
        if scene.options.method != "coal" or scene.n_pairs == 0:
            return np.asarray(scene.collides(q, with_margin=True), dtype=bool)
        pool = scene.margin_pool if scene.margin_pool is not None else scene.pool
        q = np.ascontiguousarray(q, dtype=float)
        return np.asarray(pin.computeCollisionsInParallel(1, pool, q.T, True), dtype=bool)

    def edge(self, a: FloatArray, b: FloatArray, att_a: FloatArray
             ) -> tuple[bool, FloatArray]:
        """(free, attitude at b) of the straight edge a → b starting at attitude att_a.

        Attitudes are state coordinates: yaw (1,) or quaternion (4,).
        """
        m = max(2, int(np.ceil(np.max(np.abs(b - a)) / self.edge_step)) + 1)
        s = np.linspace(0.0, 1.0, m)[:, None]
        pts = a + s * (b - a)
        return self.path(pts, att_a)

    def path(self, pts: FloatArray, att0: FloatArray) -> tuple[bool, FloatArray]:
        """(free, final attitude) of a piecewise-linear joint path from attitude att0."""
        if np.any(pts < self.lo) or np.any(pts > self.hi):
            return False, att0
        att = attitude_along(self.kin, pts, self.kind.element(att0))
        q = place_along(self.chaser, self.kin, pts, att, self.r_cm).q
        self.checks += pts.shape[0]
        free = not bool(np.any(self.collides(q)))
        return free, self.kind.coords(att[-1])
