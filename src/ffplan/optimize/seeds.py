"""Seeds of the steering optimiser: the straight joint path, and a kinematic RRT-Connect.

When the straight joint path start → goal collides, a collision-free joint path around the
obstacles is found by a bi-directional RRT in joint space (RRT-Connect: one tree grows towards a
random sample, the other greedily towards the new vertex). With zero momentum the base attitude
along a path depends on the path, so every vertex carries the attitude its tree path leads to
(tree A from the start attitude; tree B from the goal attitude, which a path reversed exactly
undoes) and every edge is checked with coal at the base pose it implies, on joint steps no
larger than ``edge_step_rad``. The attitudes of the two trees do not match where they connect:
that mismatch, like the rest of the attitude goal, is what the optimiser then steers; a
connection is kept only if the whole path, followed from the start with the attitudes it
produces itself, is collision-free (otherwise the trees grow on; the first connection is the
fallback). The path is shortened by random shortcuts (re-checked the same way).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.collision.scene import CollisionScene
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import attitude_along, place_along


@dataclass(frozen=True)
class RRTConnectOptions:
    """Settings of :func:`rrt_connect`.

    Attributes:
        step_rad: largest extension (Euclidean norm in joint space, rad).
        edge_step_rad: largest joint change between checked configurations (rad).
        max_vertices: give up after this many vertices in both trees.
        shortcut_rounds: random shortcut attempts on the found path.
        max_rejections: connections whose path collides with its own attitudes before the
            first of them is returned anyway (the optimiser then has to clear it).
        sample_span_rad: continuous joints are sampled within this of the start/goal range.
    """

    step_rad: float = 0.6
    edge_step_rad: float = 0.02
    max_vertices: int = 4000
    shortcut_rounds: int = 60
    max_rejections: int = 4
    sample_span_rad: float = np.pi


class JointTree:
    """A tree in joint space whose vertices carry the attitude their tree path leads to."""

    def __init__(self, theta: FloatArray, att: FloatArray) -> None:
        self.theta = [np.asarray(theta, dtype=float)]
        self.att = [np.asarray(att, dtype=float)]
        self.parent = [-1]

    def nearest(self, q: FloatArray) -> int:
        """Index of the vertex nearest to q (Euclidean in joint space)."""
        return int(np.argmin(np.linalg.norm(np.asarray(self.theta) - q, axis=1)))

    def path(self, i: int) -> list[FloatArray]:
        """Joint vectors from vertex i back to the root."""
        out = []
        while i >= 0:
            out.append(self.theta[i])
            i = self.parent[i]
        return out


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


def densify(path: FloatArray, step: float) -> FloatArray:
    """The waypoint path with joint steps of at most ``step`` (rad) between rows."""
    path = np.asarray(path, dtype=float)
    if path.shape[0] < 2:
        return path.copy()
    d = np.diff(path, axis=0)
    per = np.maximum(1, np.ceil(np.max(np.abs(d), axis=1) / step)).astype(int)
    seg = np.repeat(np.arange(per.size), per)  # segment of every new row
    k = np.arange(seg.size) - np.repeat(np.cumsum(per) - per, per) + 1  # 1..per within it
    s = k * (1.0 / per[seg])  # as np.linspace(0, 1, per + 1)[1:] has it, the last exactly 1
    s[k == per[seg]] = 1.0
    s = s[:, None]
    return np.vstack([path[:1], path[seg] + s * d[seg]])


def rrt_connect(check: EdgeChecker, theta_start: FloatArray, att_start: FloatArray,
                theta_goal: FloatArray, att_goal: FloatArray, rng: np.random.Generator,
                options: RRTConnectOptions | None = None) -> FloatArray | None:
    """A collision-free joint path (waypoints (m, n)) start → goal, or None.

    Args:
        check: edge checker of the chaser's scene (with its planning margin).
        theta_start: start joints (rad).
        att_start: start attitude (yaw (1,) or quaternion (4,)).
        theta_goal: goal joints (rad).
        att_goal: goal attitude.
        rng: random generator (same seed, same path).
        options: settings (``edge_step_rad`` is the checker's).
    """
    o = options or RRTConnectOptions()
    lo = np.maximum(check.lo, np.minimum(theta_start, theta_goal) - o.sample_span_rad)
    hi = np.minimum(check.hi, np.maximum(theta_start, theta_goal) + o.sample_span_rad)
    ta, tb = JointTree(theta_start, att_start), JointTree(theta_goal, att_goal)
    free, _ = check.edge(theta_start, theta_goal, np.atleast_1d(att_start))
    if free:
        return np.vstack([theta_start, theta_goal])
    trees = [ta, tb]
    fallback = None
    rejections = 0
    while len(ta.theta) + len(tb.theta) < o.max_vertices:
        target = rng.uniform(lo, hi)
        grow, other = trees
        new = extend(grow, target, o.step_rad, check)
        if new is not None:
            reached = connect(other, grow.theta[new], o.step_rad, check)
            if reached is not None:
                pa = grow.path(new)[::-1]
                pb = other.path(reached)
                path = np.vstack(pa + pb) if grow is ta else np.vstack(pb[::-1] + pa[::-1])
                # tree B's vertices carry attitudes from the goal; followed from the start the
                # base arrives elsewhere: keep the path only if it is free with its own attitudes
                free, _ = check.path(densify(path, check.edge_step), np.atleast_1d(att_start))
                if free:
                    return _shortcut(path, np.atleast_1d(att_start), check, rng, o)
                if fallback is None:
                    fallback = path
                rejections += 1
                if rejections >= o.max_rejections:
                    break
        trees.reverse()
    return None if fallback is None else _shortcut(fallback, np.atleast_1d(att_start), check,
                                                   rng, o)


def extend(tree: JointTree, target: FloatArray, step: float, check: EdgeChecker) -> int | None:
    """One step of at most ``step`` from the nearest vertex towards target: the new index."""
    i = tree.nearest(target)
    a = tree.theta[i]
    d = target - a
    dist = float(np.linalg.norm(d))
    b = target if dist <= step else a + d * (step / dist)
    free, att_b = check.edge(a, b, tree.att[i])
    if not free:
        return None
    tree.theta.append(b)
    tree.att.append(att_b)
    tree.parent.append(i)
    return len(tree.theta) - 1


def connect(tree: JointTree, target: FloatArray, step: float, check: EdgeChecker) -> int | None:
    """Extend greedily towards target; the vertex index that reaches it, or None."""
    while True:
        new = extend(tree, target, step, check)
        if new is None:
            return None
        if np.allclose(tree.theta[new], target):
            return new


def _shortcut(path: FloatArray, att0: FloatArray, check: EdgeChecker,
              rng: np.random.Generator, o: RRTConnectOptions) -> FloatArray:
    """Random shortcuts between waypoints, each kept if the whole path stays free."""
    for _ in range(o.shortcut_rounds):
        if path.shape[0] <= 2:
            break
        i, j = sorted(rng.choice(path.shape[0], size=2, replace=False))
        if j - i < 2:
            continue
        trial = np.vstack([path[: i + 1], path[j:]])
        free, _ = check.path(densify(trial, check.edge_step), att0)
        if free:
            path = trial
    return path


def resample(path: FloatArray, count: int) -> tuple[FloatArray, FloatArray]:
    """(u, samples) of a waypoint path at ``count`` points uniform in arc length."""
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    u = s / s[-1] if s[-1] > 0 else np.linspace(0.0, 1.0, path.shape[0])
    uu = np.linspace(0.0, 1.0, count)
    out = np.column_stack([np.interp(uu, u, path[:, j]) for j in range(path.shape[1])])
    return uu, out
