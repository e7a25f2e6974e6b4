"""Link–obstacle (and self) collision and distance with coal, batched over configurations."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import coal
import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from ffplan._types import BoolArray, FloatArray, IntArray
from ffplan.bounds import Bound, bounded, check_fields
from ffplan.collision.moving import MovingObstacles
from ffplan.collision.obstacles import Obstacle
from ffplan.collision.point_method import box_frames, link_points, points_in_boxes
from ffplan.errors import OptionError
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.kinematics import BatchKinematics
from ffplan.target import TargetMotion

#: the collision checkers: coal's exact geometry, or the paper's point method (Algorithm 3)
COLLISION_METHODS = ("coal", "points")


@dataclass(frozen=True)
class CollisionOptions:
    """How collisions are checked.

    Attributes:
        method: ``"coal"`` (exact geometry, the default) or ``"points"`` (Algorithm 3).
        h_rrt: sections per link for the point test.
        self_collision: also check pairs of non-adjacent bodies of the chaser (None: as the
            base kind says: on for free-flying 3D arms, off in the plane).
        base_vs_obstacles: also check the satellite body against the obstacles.
        margin_m: the hard clearance (m) from every obstacle that sets none of its own
            (``[planner] clearance``; coal only). The trees, the optimiser and the final
            continuous verdict keep it.
        convex_hulls: check the chaser's mesh geometry through the meshes' convex hulls
            (GJK on hulls instead of BVH traversal: several times faster). A hull contains its
            mesh, so this never misses a collision; it can only report one a little early
            (in concavities).
        self_margin_m: the hard clearance (m) between the chaser's own non-adjacent bodies
            and the satellite (``[planner] self_clearance``), where self pairs are checked.
    """

    method: str = "coal"
    h_rrt: int = bounded(10, Bound(int, above=0))
    self_collision: bool | None = bounded(None, Bound(bool, optional=True))
    base_vs_obstacles: bool = True
    margin_m: float = bounded(0.005, Bound(minimum=0.0, unit="m"))
    convex_hulls: bool = True
    self_margin_m: float = bounded(0.0, Bound(minimum=0.0, unit="m"))

    def __post_init__(self) -> None:
        check_fields(self)
        if self.method not in COLLISION_METHODS:
            raise OptionError("method", f"unknown method {self.method!r}; valid: "
                              f"{', '.join(COLLISION_METHODS)}")


def _use_convex_hull(go: pin.GeometryObject) -> None:
    geom = go.geometry
    if isinstance(geom, coal.BVHModelBase) and geom.num_vertices > 0:
        geom.buildConvexHull(True, "Qt")
        go.geometry = geom.convex


def _cold_started(pool: pin.GeometryPool) -> pin.GeometryPool:
    """The pool with every GJK call starting from coal's default guess.

    Pinocchio's geometry data warm-start GJK from the previous query's separating direction
    (``enable_cached_gjk_guess``), and near a pair's margin the start changes the verdict (a
    distance of 0.0049995 m against 0.005 m was a collision from one start and not from
    another). In a pool, which configurations a thread's data saw before depends on how the
    batch was split over the threads, so the trees depended on the thread count.
    """
    with warnings.catch_warnings():  # coal deprecates the flag, but Pinocchio sets it
        warnings.simplefilter("ignore", DeprecationWarning)
        for gd in pool.getGeometryDatas():
            for req in gd.collisionRequests:
                req.enable_cached_gjk_guess = False
                req.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
    return pool


def _adjacent(model: pin.Model, ja: int, jb: int) -> bool:
    return ja == jb or model.parents[ja] == jb or model.parents[jb] == ja


class CollisionScene:
    """The chaser's collision geometry plus the obstacles, checked for many configurations.

    Obstacles on the target (``Obstacle.on_target``) move with it. The scene's own geometry
    and pools (``collides``, ``pair_distances``, ...) hold them at their pose at t = 0;
    :attr:`moving` places them at any time (the distances of
    :class:`~ffplan.collision.distance.PairDistances`, the optimiser's clearance rows and the
    continuous verdict take the times), and :meth:`at` is a still scene at one time.

    Args:
        chaser: the system (its collision geometry comes from the URDF).
        obstacles: obstacles fixed in CS_ine, or in the target's body frame (``on_target``).
        options: method and which pairs to check.
        n_threads: threads for ``pin.computeCollisionsInParallel`` (each configuration is
            checked whole by one thread: the answers do not depend on the count).
        target: the target's motion (None: no target; then no obstacle may be on it).

    Attributes:
        moving: the obstacles on the target (None: none, every obstacle is still).

    Raises:
        ValueError: an obstacle is on the target but there is no target.
    """

    def __init__(
        self,
        chaser: ChaserModel,
        obstacles: list[Obstacle],
        options: CollisionOptions | None = None,
        n_threads: int = 1,
        target: TargetMotion | None = None,
    ) -> None:
        self.chaser = chaser
        self.obstacles = list(obstacles)
        self.options = options or CollisionOptions()
        self.n_threads = n_threads
        self.target = target
        riding = [ob.name for ob in self.obstacles if ob.on_target]
        if riding and target is None:
            raise ValueError(f"obstacle {riding[0]!r} is on the target, but the scene has no "
                             "target motion")
        chosen = self.options.self_collision
        default = chaser.kind.policy.self_collision_default
        self.self_collision = default if chosen is None else chosen
        model = chaser.model
        gm, self.obstacle_ids = self._geometry_model()
        self.geometry_model = gm
        self._n_pairs = len(gm.collisionPairs)  # fixed once built (a cheap check per call)
        self.pool = _cold_started(pin.GeometryPool(model, gm, max(1, n_threads)))
        #: (P,) index into ``obstacles`` of each pair's obstacle, −1 for self pairs
        self.pair_obstacle = self._pair_obstacle()
        self.pair_margins = self._pair_margins()
        self.moving = self._moving(gm) if riding else None
        self.margin_pool = self._margin_pool() if np.any(self.pair_margins > 0.0) else None
        self.data = model.createData()
        self.geometry_data = gm.createData()
        self.kinematics = BatchKinematics(model, chaser.kind)
        self._point_setup = None
        if self.options.method == "points" and self.obstacles:
            self._point_setup = box_frames(self.fixed_obstacles(0.0))
        # chain of the point test: joint origins of the arm, then the end effector
        frame = model.frames[chaser.ee_frame_id]
        self._chain_joints = [*range(2, model.njoints), int(frame.parentJoint)]
        offsets = [np.zeros(3)] * (model.njoints - 2) + [np.array(frame.placement.translation)]
        self._chain_offsets = np.array(offsets)

    def _geometry_model(self) -> tuple[pin.GeometryModel, list[int]]:
        """The chaser's geometry plus the obstacles, with the pairs to check; obstacle ids."""
        model = self.chaser.model
        gm = self.chaser.collision_model.copy()
        robot_ids = list(range(gm.ngeoms))
        if self.options.convex_hulls:
            for go in gm.geometryObjects:
                _use_convex_hull(go)
        obstacle_ids = []
        pose0 = self._target_pose(0.0) if self.target is not None else None
        for k, ob in enumerate(self.obstacles):
            placement = pose0 * ob.placement() if ob.on_target and pose0 is not None \
                else ob.placement()
            go = pin.GeometryObject(f"{ob.name}_{k}", 0, 0, placement, ob.geometry())
            obstacle_ids.append(gm.addGeometryObject(go))
        for i in robot_ids:
            joint = gm.geometryObjects[i].parentJoint
            if joint == 1 and not self.options.base_vs_obstacles:
                continue
            for o in obstacle_ids:
                gm.addCollisionPair(pin.CollisionPair(i, o))
        if self.self_collision:
            for a in robot_ids:
                for b in robot_ids:
                    ja = gm.geometryObjects[a].parentJoint
                    jb = gm.geometryObjects[b].parentJoint
                    if a < b and not _adjacent(model, ja, jb):
                        gm.addCollisionPair(pin.CollisionPair(a, b))
        return gm, obstacle_ids

    def _target_pose(self, t: float) -> pin.SE3:
        """The target's pose (body frame → CS_ine) at time t (s)."""
        assert self.target is not None
        p, R = self.target.pose(t)
        return pin.SE3(R[0], p[0])

    def _moving(self, gm: pin.GeometryModel) -> MovingObstacles:
        """The obstacles on the target, as they sit in the geometry model ``gm``."""
        assert self.target is not None
        riding = [k for k, ob in enumerate(self.obstacles) if ob.on_target]
        on_target = np.array([ob.on_target for ob in self.obstacles] + [False], dtype=bool)
        return MovingObstacles.in_geometry(
            self.target, gm, [self.obstacle_ids[k] for k in riding],
            [self.obstacles[k].placement() for k in riding], on_target[self.pair_obstacle])

    def fixed_obstacles(self, t: float) -> list[Obstacle]:
        """The obstacles with those on the target fixed in CS_ine where they are at time t (s)."""
        if self.target is None:
            return list(self.obstacles)
        pose = self._target_pose(t)
        out = []
        for ob in self.obstacles:
            if not ob.on_target:
                out.append(ob)
                continue
            M = pose * ob.placement()
            with warnings.catch_warnings():  # gimbal lock: any of the equivalent angles do
                warnings.simplefilter("ignore", UserWarning)
                zyx = Rotation.from_matrix(np.array(M.rotation)).as_euler("ZYX")
            out.append(replace(ob, center=np.array(M.translation), rotation_zyx=zyx,
                               on_target=False))
        return out

    def at(self, t: float) -> CollisionScene:
        """A still scene: the obstacles on the target fixed where they are at time t (s).

        No target: its pools answer for that instant (the trees' and the end states' checks).
        """
        return CollisionScene(self.chaser, self.fixed_obstacles(t), self.options,
                              self.n_threads)

    def _pair_margins(self) -> FloatArray:
        """The hard clearance (m) of every collision pair.

        Obstacle pairs: the obstacle's own ``clearance`` or ``margin_m``; self pairs:
        ``self_margin_m``.
        """
        o = self.options
        per_obstacle = [o.margin_m if ob.clearance_m is None else ob.clearance_m
                        for ob in self.obstacles]
        # the self pairs' obstacle index is −1: the last entry
        return np.array([*per_obstacle, o.self_margin_m], dtype=float)[self.pair_obstacle]

    def _pair_obstacle(self) -> IntArray:
        """(P,) index into ``obstacles`` of each pair's obstacle, −1 for self pairs."""
        index = {gid: k for k, gid in enumerate(self.obstacle_ids)}
        return np.array([index.get(p.second, -1) for p in self.geometry_model.collisionPairs],
                        dtype=int)

    def pair_label(self, pair: int) -> str:
        """Names of the two geometries of a pair, without the ``_k`` suffixes."""
        objs = self.geometry_model.geometryObjects
        p = self.geometry_model.collisionPairs[pair]
        return "–".join(objs[i].name.rsplit("_", 1)[0] for i in (p.first, p.second))

    def _margin_pool(self) -> pin.GeometryPool:
        """A pool whose pairs count distances below their hard clearance as collisions."""
        gm = self.geometry_model
        pool = _cold_started(pin.GeometryPool(self.chaser.model, gm, max(1, self.n_threads)))
        for gd in pool.getGeometryDatas():
            for req, margin in zip(gd.collisionRequests, self.pair_margins, strict=True):
                req.security_margin = float(margin)
        return pool

    def closer_than_margins(self, q: FloatArray) -> list[str]:
        """Pairs closer than their hard clearance at one configuration: 'a–b (d < m m)'."""
        out = []
        for k, (_, _, d, _, _) in enumerate(self.pair_distances(q)):
            if d < self.pair_margins[k]:
                out.append(f"{self.pair_label(k)} ({max(d, 0.0):.4g} m < "
                           f"{self.pair_margins[k]:.4g} m)")
        return out

    @property
    def has_margins(self) -> bool:
        """Whether some pair has a hard clearance above zero (``collides(with_margin=True)``)."""
        return self.margin_pool is not None

    @property
    def n_pairs(self) -> int:
        """Number of collision pairs checked by coal."""
        return self._n_pairs

    def collides(self, q: FloatArray, with_margin: bool = False) -> BoolArray:
        """Whether each configuration collides.

        Args:
            q: Pinocchio configurations with the base placed in CS_ine, shape (B, nq).
            with_margin: count distances below each pair's hard clearance as collisions.

        Returns:
            (B,) bool.
        """
        q = np.ascontiguousarray(np.atleast_2d(q), dtype=float)
        if self.options.method == "points":
            return self._points_collide(q)
        if self.n_pairs == 0:
            return np.zeros(q.shape[0], dtype=bool)
        pool = self.margin_pool if with_margin and self.margin_pool is not None else self.pool
        res = pin.computeCollisionsInParallel(self.n_threads, pool, q.T, True)
        return np.asarray(res, dtype=bool)

    def _points_collide(self, q: FloatArray) -> BoolArray:
        if self._point_setup is None:
            return np.zeros(q.shape[0], dtype=bool)
        chaser = self.chaser
        theta = q[:, chaser.nq_base :]
        pts_base = self.kinematics.points(theta, self._chain_joints, self._chain_offsets)
        R, p = base_pose(chaser, q)
        chain = p[:, None, :] + np.einsum("bij,bpj->bpi", R, pts_base)
        points = link_points(chain, self.options.h_rrt)
        corners, edges, edge_sq = self._point_setup
        return points_in_boxes(points, corners, edges, edge_sq, chaser.kind.workspace_dim)

    def min_distance(self, q: FloatArray) -> float:
        """Smallest distance (m) over the checked pairs at one configuration; < 0 penetrates."""
        if self.n_pairs == 0:
            return float("inf")
        pin.updateGeometryPlacements(
            self.chaser.model, self.data, self.geometry_model, self.geometry_data, q
        )
        pin.computeDistances(self.geometry_model, self.geometry_data)
        return float(min(r.min_distance for r in self.geometry_data.distanceResults))

    def pair_distances(self, q: FloatArray) -> list[tuple[int, int, float, FloatArray, FloatArray]]:
        """(geom a, geom b, distance, nearest point on a, on b) of every pair at one config."""
        pin.updateGeometryPlacements(
            self.chaser.model, self.data, self.geometry_model, self.geometry_data, q
        )
        pin.computeDistances(self.geometry_model, self.geometry_data)
        out = []
        for pair, res in zip(
            self.geometry_model.collisionPairs, self.geometry_data.distanceResults, strict=True
        ):
            out.append((pair.first, pair.second, float(res.min_distance),
                        np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2())))
        return out

    def colliding_pairs(self, q: FloatArray) -> list[str]:
        """Names of the colliding pairs at one configuration (for messages)."""
        q = np.asarray(q, dtype=float)
        if self.options.method == "points":
            return ["link (point test)"] if bool(self._points_collide(q[None, :])[0]) else []
        pin.updateGeometryPlacements(
            self.chaser.model, self.data, self.geometry_model, self.geometry_data, q
        )
        pin.computeCollisions(self.geometry_model, self.geometry_data, False)
        names = []
        objs = self.geometry_model.geometryObjects
        for pair, res in zip(
            self.geometry_model.collisionPairs, self.geometry_data.collisionResults, strict=True
        ):
            if res.isCollision():
                names.append(f"{objs[pair.first].name}–{objs[pair.second].name}")
        return names


def base_pose(chaser: ChaserModel, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Base rotation (B, 3, 3) and position (B, 3) from a batch of configurations."""
    position, g = chaser.kind.layout.split_q(np.atleast_2d(q))
    return chaser.kind.matrix(g), np.array(position)
