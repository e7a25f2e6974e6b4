"""The continuous clearance verdict: proof that every pair keeps its hard clearance between rows.

The motion is the one trajectory.csv describes: between two rows the joints move linearly and
the base follows by zero momentum. For a piece [s0, s1] of a segment, every point of body i
moves by at most δ_i·(s1 − s0) from where it is at either end (:class:`MotionBound`), and the
distance of a pair moves by at most the motion of its points (1-Lipschitz), so along the piece

    d(s) ≥ (d(s0) + d(s1) − λ·(s1 − s0)) / 2,   λ = δ_a (+ δ_b for a pair of chaser bodies).

Obstacles on the moving target (``CollisionScene.moving``) are placed at each row's time, a
piece's middle at the time interpolated between its rows; no point of them moves faster than
``speed_bound_m_s`` (v), so a pair with one adds v·(t_(k+1) − t_k) to λ over row step k.

A piece whose bound reaches the pair's clearance is proven; otherwise it is halved and the
configuration at its middle evaluated (joints interpolated, the attitude by one step of the
replay's scheme from the segment's first row), down to ``max_depth`` halvings. A distance below
the clearance at any evaluated configuration is a violation; a piece still unproven at the
deepest level, or when the evaluations run out (a counted budget: ``EVALUATIONS_PER_SEGMENT``
per segment), counts as one too (the verdict never guesses). Distances are coal's distance
queries (:class:`PairDistances`), not its collide path.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.collision.distance import PairDistances
from ffplan.collision.scene import CollisionScene
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.motion_bound import MotionBound
from ffplan.simulation.replay import place_along, segment_rates

#: halvings of a segment before a piece that cannot be proven counts as a violation
MAX_DEPTH = 14
#: configurations the proof may evaluate between the rows: per segment, and in all
EVALUATIONS_PER_SEGMENT, MIN_EVALUATIONS = 40, 20_000
#: pairs from which on a scene's distances are pruned (below it every pair is computed
#: everywhere: the bookkeeping would cost more than the queries it saves)
PRUNE_MIN_PAIRS = 16
#: a distance must exceed its clearance by this much (m): a touching pair (distance 0 against
#: a clearance of 0, as coal reports some overlaps) is not clear
TOLERANCE_M = 1e-9


@dataclass(frozen=True)
class PairMinimum:
    """The smallest distance of a group of pairs (one obstacle, or the chaser's self pairs).

    Attributes:
        name: the obstacle's name, or ``"self"``.
        clearance_m: its hard clearance (m).
        min_distance_m: the smallest distance at the evaluated configurations (m).
        pair: the pair where it occurs (``link–obstacle``).
        t_s: when (s).
    """

    name: str
    clearance_m: float
    min_distance_m: float
    pair: str
    t_s: float

    def to_json(self) -> dict[str, Any]:
        """The summary's record."""
        return {"name": self.name, "clearance_m": self.clearance_m,
                "min_distance_m": self.min_distance_m, "pair": self.pair, "t_s": self.t_s}


@dataclass(frozen=True)
class ClearanceVerdict:
    """Outcome of :meth:`MotionCertifier.certify`.

    Attributes:
        collision_free: every pair keeps its hard clearance along the continuous motion.
        reason: why not ("" when proven).
        obstacles: the minimum per obstacle.
        self_pairs: the minimum over the self pairs (None: none checked).
        failed_segments: segments (row k to k + 1) where the proof failed.
        evaluations: configurations whose distances were computed.
    """

    collision_free: bool
    reason: str
    obstacles: list[PairMinimum]
    self_pairs: PairMinimum | None
    failed_segments: IntArray = field(default_factory=lambda: np.zeros(0, dtype=int))
    evaluations: int = 0

    def to_json(self) -> dict[str, Any]:
        """The summary's ``clearance`` block."""
        d = [o.min_distance_m for o in self.obstacles]
        return {"method": "continuous", "proven": self.collision_free, "reason": self.reason,
                "min_obstacle_distance_m": min(d) if d else None,
                "obstacles": [o.to_json() for o in self.obstacles],
                "self": None if self.self_pairs is None else self.self_pairs.to_json(),
                "evaluations": self.evaluations}


class MotionCertifier:
    """Proves (or refutes) the hard clearances of a scene along joint paths.

    Args:
        scene: the collision scene: its pairs and their clearances (``pair_margins``).
        max_depth: halvings of a segment before a piece that cannot be proven fails.
        prune: compute a pair's distance only where it can matter: where its bound from the
            last distance computed (less the motion since) comes near its clearance, or where
            it could still be its group's nearest pair. The verdict, the failed segments and
            the minima per obstacle are those of computing every pair everywhere (False, the
            reference the tests compare with); only ``evaluations`` counts fewer pair queries.
    """

    def __init__(self, scene: CollisionScene, max_depth: int = MAX_DEPTH,
                 prune: bool = True) -> None:
        self.scene = scene
        self.chaser = scene.chaser
        self.kin = BatchKinematics(scene.chaser.model, scene.chaser.kind)
        self.moving = scene.moving
        self.distances = PairDistances(scene.chaser.model, scene.geometry_model, scene.moving)
        self.bound = MotionBound(scene.chaser, scene.geometry_model)
        self.max_depth = max_depth
        objs = scene.geometry_model.geometryObjects
        pairs = scene.geometry_model.collisionPairs
        self.margins = np.asarray(scene.pair_margins, dtype=float)
        self.obstacle = scene.pair_obstacle
        self.body_a = np.array([int(objs[p.first].parentJoint) - 1 for p in pairs], dtype=int)
        self.body_b = np.array([int(objs[p.second].parentJoint) - 1 for p in pairs], dtype=int)
        self.labels = [scene.pair_label(k) for k in range(len(pairs))]
        self.prune = prune and len(pairs) >= PRUNE_MIN_PAIRS
        # the group of every pair: an obstacle's index, or one more for the self pairs
        self.n_groups = len(scene.obstacles) + 1
        self.group = np.where(self.obstacle < 0, self.n_groups - 1, self.obstacle).astype(int)
        self.members = [np.flatnonzero(self.group == g) for g in range(self.n_groups)]

    def certify(self, theta: FloatArray, att: FloatArray, r_cm: FloatArray,
                t: FloatArray | None = None) -> ClearanceVerdict:
        """The verdict for the motion through joint rows theta (N, n) with attitudes att.

        Args:
            theta: joint rows (rad).
            att: the replay's base attitude at each row (yaw (N,) or quaternions (N, 4)).
            r_cm: the fixed system CoM in CS_ine (m).
            t: times of the rows (s; default: the row index). Required (else ValueError) when
                obstacles move with the target: each row's distances are taken at its time.
        """
        theta = np.atleast_2d(np.asarray(theta, dtype=float))
        N = theta.shape[0]
        if self.moving is not None and (t is None or np.size(t) != N):
            raise ValueError(f"obstacles move with the target: the verdict needs the times of "
                             f"the {N} rows (t), got {'none' if t is None else np.size(t)}")
        t = np.arange(N, dtype=float) if t is None else np.asarray(t, dtype=float)
        if self.distances.n_pairs == 0:
            return ClearanceVerdict(True, "", [], None)
        start = self.distances.evaluations
        q = place_along(self.chaser, self.kin, theta, att, r_cm).q
        lam = self._pair_motion(np.diff(theta, axis=0), np.diff(t))
        D, E = self._rows(q, lam, t)
        track = _Minima(E, t, self.margins.size)
        fail = _Failures()
        for row in np.flatnonzero(np.any(D < self.margins + TOLERANCE_M, axis=1)).tolist():
            # a row below its clearance fails both segments it ends and starts
            fail.add([max(0, row - 1), min(row, max(N - 2, 0))],
                     self._violation(D[row], t[row]))
        if N >= 2:
            self._bisect(theta, np.asarray(att), r_cm, t, D, lam, track, fail)
        return ClearanceVerdict(not fail.segments, fail.reason(), self._obstacle_minima(track),
                                self._self_minimum(track),
                                np.array(sorted(fail.segments), dtype=int),
                                self.distances.evaluations - start)

    def _pair_motion(self, dtheta: FloatArray, dt: FloatArray) -> FloatArray:
        """(S, P) λ: how far each pair's distance can move over each row step (m)."""
        delta = self.bound.body_motion(dtheta)  # (S, nb)
        own = self.obstacle < 0
        lam = delta[:, self.body_a] + np.where(own[None, :], delta[:, np.clip(self.body_b, 0,
                                                                               None)], 0.0)
        if self.moving is not None:  # a moving obstacle's points: at most v·Δt
            lam = lam + self.moving.speed_bound_m_s * np.abs(dt)[:, None] * self.moving.pair_moving
        return lam

    def _rows(self, q: FloatArray, lam: FloatArray, t: FloatArray
              ) -> tuple[FloatArray, FloatArray]:
        """(D, E) at the rows: D lower bounds of every pair's distance, E the distances computed.

        Without pruning every pair is computed at every row (D = E). With it, a pair is computed
        at the first row and at every row where its bound (its last distance less the motion
        since, λ) at the next row would fall below its clearance, or where it could still be
        the nearest pair of its group (obstacle, or the self pairs) at the rows; elsewhere
        D holds the bound and E +∞. A row left out has a bound at or above the clearance, and
        so does the next one, so every segment with a pair left out at one of its ends is
        proven as it would be from the distances; the group minima at the rows are exact.
        """
        N, P = q.shape[0], self.margins.size
        if not self.prune:
            D = self.distances(q, t)
            return D, D
        m = self.margins + TOLERANCE_M
        group, members = self.group, self.members
        D = np.empty((N, P))
        E = np.full((N, P), np.inf)
        D[0] = E[0] = self.distances(q[:1], t[:1])[0]
        best = np.array([D[0, ks].min() if ks.size else np.inf for ks in members])
        floor = best[group]  # per pair: its group's smallest distance so far
        slack = m + np.vstack([lam, np.zeros((1, P))])  # no segment after the last row
        for i in range(1, N):
            low = D[i - 1] - lam[i - 1]
            D[i] = low
            ks = np.flatnonzero((low < slack[i]) | (low <= floor))
            if not ks.size:
                continue
            vals = self.distances.at(q[i], ks, float(t[i]))
            D[i, ks] = E[i, ks] = vals
            for g in set(group[ks].tolist()):  # the groups whose minimum may have moved
                new = float(np.min(E[i, members[g]]))
                if new < best[g]:
                    best[g] = new
                    floor[members[g]] = new
        return D, E

    def _bisect(self, theta: FloatArray, att: FloatArray, r_cm: FloatArray, t: FloatArray,
                D: FloatArray, lam: FloatArray, track: _Minima, fail: _Failures) -> None:
        """Halve the pieces whose bound misses a clearance until all are proven or refuted.

        D holds lower bounds of the distances at the rows (:meth:`_rows`). At a piece's middle
        the pairs it still has to prove are computed, and with pruning those that could still
        be their group's nearest; the others keep the bound their piece gives them.
        """
        start = self.distances.evaluations
        budget = max(MIN_EVALUATIONS, EVALUATIONS_PER_SEGMENT * lam.shape[0])
        m = self.margins[None, :] + TOLERANCE_M
        group = self.group
        seg = np.arange(theta.shape[0] - 1)
        s0, s1 = np.zeros(seg.size), np.ones(seg.size)
        d0, d1 = D[:-1], D[1:]
        active = np.ones(d0.shape, dtype=bool)
        for depth in range(self.max_depth + 1):
            lower = 0.5 * (d0 + d1 - lam[seg] * (s1 - s0)[:, None])
            need = active & (lower < m)
            hit = need & ((d0 < m) | (d1 < m))
            hit_rows = np.flatnonzero(hit.any(axis=1))
            if hit_rows.size:
                i = int(hit_rows[0])
                k = int(np.flatnonzero(hit[i])[0])
                s = s0[i] if d0[i, k] < m[0, k] else s1[i]
                tt = t[seg[i]] + s * (t[seg[i] + 1] - t[seg[i]])
                fail.add(seg[hit_rows].tolist(),
                         self._violation_of(k, min(d0[i, k], d1[i, k]), tt))
            need &= ~hit.any(axis=1)[:, None]
            keep = np.flatnonzero(need.any(axis=1))
            if not keep.size:
                return
            if depth == self.max_depth or self.distances.evaluations - start + keep.size \
                    > budget:
                i, k = int(keep[0]), int(np.flatnonzero(need[keep[0]])[0])
                ta = t[seg[i]] + s0[i] * (t[seg[i] + 1] - t[seg[i]])
                tb = t[seg[i]] + s1[i] * (t[seg[i] + 1] - t[seg[i]])
                fail.add(seg[keep].tolist(),
                         f"the clearance of {self.labels[k]} ({self.margins[k]:.4g} m) could "
                         f"not be proven between t = {ta:.6g} s and {tb:.6g} s")
                return
            seg, s0, s1, d0, d1, need = seg[keep], s0[keep], s1[keep], d0[keep], d1[keep], \
                need[keep]
            mid = 0.5 * (s0 + s1)
            qm = self._configurations(theta, att, r_cm, seg, mid)
            tm = t[seg] + mid * (t[seg + 1] - t[seg])
            if self.prune:
                half = lam[seg] * (0.5 * (s1 - s0))[:, None]
                low = np.maximum(d0, d1) - half  # what the piece bounds at its middle
                ask = need | (low <= track.group_minima(group)[group][None, :])
                Dm = self.distances.some(qm, ask, low, tm)
                track.add(np.where(ask, Dm, np.inf), tm)
            else:
                Dm = self.distances(qm, tm)
                track.add(Dm, tm)
            seg = np.r_[seg, seg]
            s0, s1 = np.r_[s0, mid], np.r_[mid, s1]
            d0, d1 = np.vstack([d0, Dm]), np.vstack([Dm, d1])
            active = np.vstack([need, need])

    def _configurations(self, theta: FloatArray, att: FloatArray, r_cm: FloatArray,
                        seg: IntArray, s: FloatArray) -> FloatArray:
        """Configurations at fractions s of segments seg: one step of the replay's scheme."""
        th_a = theta[seg]
        th_s = th_a + s[:, None] * (theta[seg + 1] - th_a)
        w0, wh, w1 = segment_rates(self.kin, np.stack([th_a, th_s], axis=1))
        a = self.chaser.kind.rk4_step(att[seg], w0[:, 0], wh[:, 0], w1[:, 0])
        return place_along(self.chaser, self.kin, th_s, a, r_cm).q

    def _violation(self, d: FloatArray, t: float) -> str:
        k = int(np.argmin(d - self.margins))
        return self._violation_of(k, float(d[k]), t)

    def _violation_of(self, k: int, d: float, t: float) -> str:
        what = "collides" if d <= 0.0 else f"comes to {d:.4g} m"
        return (f"{self.labels[k]} {what} at t = {t:.6g} s (its clearance: "
                f"{self.margins[k]:.4g} m)")

    def _obstacle_minima(self, track: _Minima) -> list[PairMinimum]:
        out = []
        for j, ob in enumerate(self.scene.obstacles):
            pairs = np.flatnonzero(self.obstacle == j)
            if pairs.size:
                out.append(track.minimum(pairs, ob.name, self.labels, self.margins))
        return out

    def _self_minimum(self, track: _Minima) -> PairMinimum | None:
        pairs = np.flatnonzero(self.obstacle < 0)
        if not pairs.size:
            return None
        return track.minimum(pairs, "self", self.labels, self.margins)


class _Failures:
    """The segments where the proof failed, and the reason of the earliest one."""

    def __init__(self) -> None:
        self.segments: set[int] = set()
        self._reasons: dict[int, str] = {}

    def add(self, segments: list[int], why: str) -> None:
        """Segments that failed; ``why`` says why for the first of them."""
        self.segments.update(int(g) for g in segments)
        if segments and min(segments) not in self._reasons:
            self._reasons[int(min(segments))] = why

    def reason(self) -> str:
        """The earliest failure's reason ("" when none failed)."""
        return self._reasons[min(self._reasons)] if self._reasons else ""


class _Minima:
    """The smallest distance of every pair seen so far, and when."""

    def __init__(self, D: FloatArray, t: FloatArray, n_pairs: int) -> None:
        self.d = np.full(n_pairs, np.inf)
        self.t = np.zeros(n_pairs)
        self.add(D, t)

    def add(self, D: FloatArray, t: FloatArray) -> None:
        if not D.shape[0]:
            return
        row = np.argmin(D, axis=0)
        d = D[row, np.arange(D.shape[1])]
        better = d < self.d
        self.d[better], self.t[better] = d[better], np.asarray(t)[row[better]]

    def group_minima(self, group: IntArray) -> FloatArray:
        """The smallest distance seen so far in every group of pairs."""
        out = np.full(int(group.max()) + 1 if group.size else 0, np.inf)
        np.minimum.at(out, group, self.d)
        return out

    def minimum(self, pairs: IntArray, name: str, labels: list[str], margins: FloatArray
                ) -> PairMinimum:
        k = int(pairs[np.argmin(self.d[pairs])])
        return PairMinimum(name, float(np.min(margins[pairs])), float(self.d[k]), labels[k],
                           float(self.t[k]))
