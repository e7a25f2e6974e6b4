"""Signed distances of every pair of a scene, on geometry whose distances coal gets right.

coal 3.0.3's penetration depth is unreliable for cylinders (measured against MuJoCo: off by
up to 0.31 m, sometimes −1.8e308, while its separation distances agree to 2e-8 m), and its
collide path with contact output off has a known false negative (a link through a disc's
axis reported free). Distances here are therefore taken with coal's distance queries (GJK,
EPA when the shapes overlap) on a copy of the scene's geometry in which every cylinder is
replaced by its circumscribed ``PRISM_SIDES``-gon prism: a convex polytope that contains the
cylinder, so a distance to it is never larger than the distance to the cylinder.

Obstacles on a moving target (:class:`~ffplan.collision.moving.MovingObstacles`) are placed at
each configuration's time before its distances are taken; a scene without them takes no times.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin

from ffplan._types import BoolArray, FloatArray, IntArray

if TYPE_CHECKING:  # moving.py imports this module's prism
    from ffplan.collision.moving import MovingObstacles

#: sides of the prism that stands for a cylinder
PRISM_SIDES = 24


def circumscribed_prism(cylinder: coal.Cylinder) -> coal.Convex:
    """The convex ``PRISM_SIDES``-gon prism that contains a coal cylinder (same axis, z)."""
    r = float(cylinder.radius) / np.cos(np.pi / PRISM_SIDES)
    half = float(cylinder.halfLength)
    ang = 2.0 * np.pi * np.arange(PRISM_SIDES) / PRISM_SIDES
    ring = np.column_stack([r * np.cos(ang), r * np.sin(ang)])
    pts = np.vstack([np.column_stack([ring, np.full(PRISM_SIDES, z)]) for z in (-half, half)])
    mesh = coal.BVHModelOBBRSS()
    mesh.beginModel(0, pts.shape[0])
    mesh.addVertices(pts)
    mesh.endModel()
    mesh.buildConvexHull(True, "Qt")
    return mesh.convex


def distance_geometry(geometry_model: pin.GeometryModel) -> pin.GeometryModel:
    """A copy of a geometry model with every cylinder replaced by its circumscribed prism."""
    gm = geometry_model.copy()
    for go in gm.geometryObjects:
        if isinstance(go.geometry, coal.Cylinder):
            go.geometry = circumscribed_prism(go.geometry)
    return gm


def configuration_times(t: FloatArray | float | None, n: int) -> FloatArray:
    """The times (n,) of n configurations (s), where obstacles move.

    Raises:
        ValueError: no time, or not one per configuration.
    """
    if t is None:
        raise ValueError("obstacles move with the target: their distances need the times of "
                         "the configurations")
    times = np.atleast_1d(np.asarray(t, dtype=float)).reshape(-1)
    if times.size != n:
        raise ValueError(f"expected one time per configuration ({n}), got {times.size}")
    return times


class PairDistances:
    """Signed distances (m) of every collision pair of a geometry model, per configuration.

    Args:
        model: the Pinocchio model the geometry hangs on.
        geometry_model: the scene's geometry with its collision pairs (copied, cylinders
            replaced by prisms).
        moving: the scene's obstacles on the target (``CollisionScene.moving``): the
            distances then need the times of the configurations; None: every obstacle is
            still and times are not needed (given, they are ignored).
    """

    def __init__(self, model: pin.Model, geometry_model: pin.GeometryModel,
                 moving: MovingObstacles | None = None) -> None:
        self.model = model
        self.moving = moving
        self.geometry_model = distance_geometry(geometry_model)
        self.data = model.createData()
        self.gdata = self.geometry_model.createData()
        with warnings.catch_warnings():  # coal deprecates the flag, but Pinocchio sets it
            warnings.simplefilter("ignore", DeprecationWarning)
            for req in self.gdata.distanceRequests:
                req.enable_signed_distance = True
                # every query from coal's default guess: a pair's distance then does not
                # depend on which configurations it was asked at before (GJK's result moves by
                # ~1e-7 m with its start), so evaluating only some pairs gives the same values
                req.enable_cached_gjk_guess = False
                req.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
        self.evaluations = 0

    @property
    def n_pairs(self) -> int:
        """Number of pairs."""
        return len(self.geometry_model.collisionPairs)

    def _poses(self, t: FloatArray | float | None, n: int
               ) -> tuple[FloatArray, FloatArray] | None:
        """The target's poses (p (n, 3), R (n, 3, 3)) at the times t (n,); None: nothing moves."""
        if self.moving is None:
            return None
        return self.moving.motion.pose(configuration_times(t, n))

    def _place(self, poses: tuple[FloatArray, FloatArray] | None, i: int) -> None:
        """Move the target's obstacles to the pose of configuration i (nothing if still)."""
        if poses is not None and self.moving is not None:
            self.moving.place_at(self.geometry_model, poses[0][i], poses[1][i])

    def __call__(self, q: FloatArray, t: FloatArray | None = None) -> FloatArray:
        """(B, P) signed distances at configurations q (B, nq); NaN is reported as −∞.

        Args:
            q: (B, nq) configurations.
            t: (B,) their times (s): required when obstacles move, ignored otherwise.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        out = np.empty((q.shape[0], self.n_pairs))
        results = self.gdata.distanceResults
        poses = self._poses(t, q.shape[0])
        for i, qi in enumerate(q):
            if poses is not None:
                self._place(poses, i)
            pin.updateGeometryPlacements(self.model, self.data, self.geometry_model,
                                         self.gdata, qi)
            pin.computeDistances(self.geometry_model, self.gdata)
            out[i] = [r.min_distance for r in results]
        self.evaluations += q.shape[0]
        return np.where(np.isnan(out), -np.inf, out)

    def at(self, q: FloatArray, pairs: IntArray, t: float | None = None) -> FloatArray:
        """The signed distances of the pairs ``pairs`` at one configuration q (nq) at time t (s).

        NaN is reported as −∞. Counts as one evaluation. ``t``: required when obstacles move,
        ignored otherwise.
        """
        gm, gd = self.geometry_model, self.gdata
        if self.moving is not None:
            self._place(self._poses(t, 1), 0)
        pin.updateGeometryPlacements(self.model, self.data, gm, gd, q)
        out = np.array([pin.computeDistance(gm, gd, k).min_distance for k in pairs.tolist()])
        self.evaluations += 1
        return np.where(np.isnan(out), -np.inf, out)

    def some(self, q: FloatArray, mask: BoolArray, fill: FloatArray,
             t: FloatArray | None = None) -> FloatArray:
        """(B, P): the distances of the pairs ``mask`` (B, P) selects at q (B, nq).

        ``fill`` (B, P) elsewhere; NaN is reported as −∞. Configurations with a pair selected
        count as evaluations. ``t`` (B,): their times (s), required when obstacles move,
        ignored otherwise.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        out = np.array(fill, dtype=float, copy=True)
        times = None if self.moving is None else configuration_times(t, q.shape[0])
        for i in np.flatnonzero(mask.any(axis=1)).tolist():
            ks = np.flatnonzero(mask[i])
            out[i, ks] = self.at(q[i], ks, None if times is None else float(times[i]))
        return out
