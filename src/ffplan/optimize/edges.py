"""The chaser's motion validator: straight joint edges checked at the base poses they imply.

With zero momentum the base attitude along a joint path depends on the path, so the state an
edge carries (:class:`ffplan.planning.roles.MotionValidator`) is the base attitude: an edge is
checked with coal at the base poses its own attitudes place the chaser at, on joint steps no
larger than ``edge_step`` (rad), and it ends at the attitude it leads to. The kinematic
RRT-Connect (:func:`ffplan.planning.rrt_connect.rrt_connect`) and the cyclic seeds
(:mod:`.loops`) grow their joint trees with it.
"""

from __future__ import annotations

from collections.abc import Callable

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


def _collides(scene: CollisionScene, q: FloatArray) -> FloatArray:
    """Collision (with the planning margin) of a few configurations, on one thread.

    Edges are short batches: a thread pool costs more than it saves on them.
    """
    if scene.options.method != "coal" or scene.n_pairs == 0:
        return np.asarray(scene.collides(q, with_margin=True), dtype=bool)
    pool = scene.margin_pool if scene.margin_pool is not None else scene.pool
    q = np.ascontiguousarray(q, dtype=float)
    return np.asarray(pin.computeCollisionsInParallel(1, pool, q.T, True), dtype=bool)


class SeedClock:
    """When a seed's configurations are checked in a scene whose obstacles move (a capture).

    A seed has no timing yet; a configuration θ is placed at the time its progress
    s = |θ − a| / (|θ − a| + |b − θ|) from the start a to the goal b takes under the capture's
    timing (``time_of``), and checked in the still scene of the nearest of the snapshot
    times, which are ``snapshot_s`` apart (built when first asked). This is a seed's
    estimate: the optimiser and the certificate hold the clearances at the true times.

    Args:
        scene: the scene with the moving obstacles.
        start, goal: the ends a and b (n,).
        time_of: path progress s ∈ [0, 1] → time (s).
        span_s: the last time (s, t_c).
        snapshot_s: the spacing of the snapshot times (s).
    """

    def __init__(self, scene: CollisionScene, start: FloatArray, goal: FloatArray,
                 time_of: Callable[[FloatArray], FloatArray], span_s: float,
                 snapshot_s: float) -> None:
        self.scene, self.a, self.b, self.time_of = scene, start, goal, time_of
        self.n = max(1, int(np.ceil(span_s / snapshot_s)))
        self.step = span_s / self.n
        self._scenes: dict[int, CollisionScene] = {}

    def collides(self, pts: FloatArray, q: FloatArray) -> FloatArray:
        """Collision of configurations q placed at the joints ``pts`` (m, n)."""
        da = np.linalg.norm(pts - self.a, axis=1)
        db = np.linalg.norm(self.b - pts, axis=1)
        s = np.where(da + db > 0.0, da / np.maximum(da + db, 1e-300), 0.0)
        k = np.clip(np.rint(self.time_of(s) / self.step), 0, self.n).astype(int)
        out = np.zeros(q.shape[0], dtype=bool)
        for i in np.unique(k):
            if i not in self._scenes:
                self._scenes[i] = self.scene.at(float(i) * self.step)
            rows = k == i
            out[rows] = _collides(self._scenes[i], q[rows])
        return out


class EdgeChecker:
    """Collision of straight joint edges at the base poses their attitudes imply.

    ``clock``: a scene whose obstacles move checks each configuration at its estimated time
    (:class:`SeedClock`); None: the scene is still.
    """

    def __init__(self, chaser: ChaserModel, scene: CollisionScene, r_cm: FloatArray,
                 edge_step: float, clock: SeedClock | None = None) -> None:
        self.chaser, self.scene, self.r_cm = chaser, scene, r_cm
        self.kind = chaser.kind
        self.kin = BatchKinematics(chaser.model, chaser.kind)
        self.edge_step = edge_step
        self.lo, self.hi = chaser.lower_limits, chaser.upper_limits
        self.checks = 0
        self.clock = clock

    def collides(self, q: FloatArray, pts: FloatArray | None = None) -> FloatArray:
        """Collision (with the planning margin) of a few configurations, on one thread.

        ``pts``: their joints (m, n), which time them when the obstacles move.
        """
        if self.clock is None or pts is None:
            return _collides(self.scene, q)
        return self.clock.collides(pts, q)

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
        free = not bool(np.any(self.collides(q, pts)))
        return free, self.kind.coords(att[-1])
