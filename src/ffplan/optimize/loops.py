"""Cyclic seeds: closed joint loops that turn the base, at a station between start and goal.

With zero momentum a closed loop in joint space turns the base by a rotation that depends only
on the loop (the holonomy of the momentum map: Vafa & Dubowsky 1990, Nakamura & Mukherjee
1991), and repeated loops add up to large reorientations. A two-link planar arm turns its
satellite only this way; a large turn (90°) needs loops well away from the straight or tree
paths, where the swept arm clears the obstacles at every attitude the loops pass through.

:func:`loop_seed` builds the path start → station → loops → station → goal:

1. stations z (vertices of the trees of step 2, and draws within the joint limits) and radii
   ρ: for every joint pair a circle through z in that pair's plane; their base rotations
   (integrated exactly, batched, from the identity) are combined into the rotation still
   needed with the fewest circles (a linear programme over both orientations of each pair: a
   reversed circle turns the base back), so each used pair runs ⌈c⌉ circles of its area
   scaled by c/⌈c⌉;
2. two exploration trees in joint space (attitude-consistent, as in :mod:`.seeds`): tree A
   from the start attitude, tree B from the goal attitude (a path of B followed backwards
   arrives exactly at the goal attitude from the attitude its vertex carries);
3. in order of loop length plus distance, each station is joined to both trees (a free edge
   from one of the nearest vertices, or a greedy extension towards it); the loops are then
   solved for the rotation between the attitudes the two legs carry at z, checked from the
   first leg's attitude, and the whole path, followed from the start with the attitudes it
   produces, is checked with coal.

The optimiser polishes the remaining residual: loop rotations add up only to first order.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np
from scipy.optimize import linprog, nnls

from ffplan._types import FloatArray, IntArray
from ffplan.optimize.gap import straight_path_attitude
from ffplan.optimize.seeds import (
    EdgeChecker,
    JointTree,
    RRTConnectOptions,
    densify,
    extend,
)
from ffplan.robot.chaser import ChaserModel
from ffplan.simulation.replay import final_attitude, place_along


@dataclass(frozen=True)
class LoopOptions:
    """Settings of :func:`loop_seed`.

    Attributes:
        n_stations: tree vertices of each tree considered as a station, per round.
        radii: loop semi-axes tried (rad; ellipses of every two of them, see :func:`_shapes`).
        points_per_loop: polygon corners of one circle.
        max_circles: most circles in one seed (a counted budget, not a guess of what a turn
            needs: a 360° turn of the paper's chaser folded clear of its obstacles takes
            tens of them).
        max_candidates: stations fully checked per round (edge, sweep, loops, whole path),
            among those that hold a coarse sweep of their turn.
        tree_vertices: vertices each exploration tree grows to, round by round (the next round
            when no station of the last one passed).
        nearest: vertices of the other tree tried for the edge that joins a station to it.
        min_rotation_rad: circles that turn the base less than this are not used.
        fit_tolerance: largest residual of the loop combination, relative to the rotation.
        sweep_step_rad: attitude step of the sweep check at a station (rad).
        loop_checks: loop sets (the shortest first, whose corners pass the sweep) checked
            for collision along their own attitudes at one station.
    """

    n_stations: int = 400
    radii: tuple[float, ...] = (0.2, 0.3, 0.45, 0.6, 0.8, 1.0, 1.25, 1.5, 2.0)
    points_per_loop: int = 48
    max_circles: int = 64
    max_candidates: int = 96
    tree_vertices: tuple[int, ...] = (300, 1000, 2000)
    nearest: int = 6
    min_rotation_rad: float = 2e-3
    fit_tolerance: float = 0.25
    sweep_step_rad: float = float(np.deg2rad(3.0))
    loop_checks: int = 8


@dataclass(frozen=True)
class LoopSeed:
    """A cyclic seed: waypoints (m, n) start → goal, the number of circles, the station."""

    waypoints: FloatArray
    loops: int
    station: FloatArray


@dataclass(frozen=True)
class _Candidate:
    """A station: vertex ``iv`` of tree ``side`` joined by an edge to vertex ``iw`` of the other."""

    cost: float  # joint path length of the two legs and the joining edge (rad)
    side: int
    iv: int
    iw: int


def loop_seed(check: EdgeChecker, start: FloatArray, att_start: FloatArray,
              goal: FloatArray, att_goal: FloatArray, need: FloatArray,
              rng: np.random.Generator, options: LoopOptions | None = None,
              rrt_options: RRTConnectOptions | None = None,
              avoid: list[FloatArray] | None = None) -> LoopSeed | None:
    """A collision-free path start → goal with loops that turn the base, or None.

    Args:
        check: edge checker of the scene (with the planning margin).
        start: start joints (rad).
        att_start: start attitude, yaw (1,) or quaternion (4,).
        goal: goal joints (rad).
        att_goal: goal attitude.
        need: the rotation a plain path leaves undone (body-frame rotation vector (3,) or yaw
            (1,)); the loops are solved for what the legs leave at their station.
        rng: draws the stations and grows the trees.
        options: settings.
        rrt_options: settings of the legs.
        avoid: stations of earlier seeds (joints): a station within 0.3 rad of one is skipped,
            so that the next seed is a different way.
    """
    o = options or LoopOptions()
    n = start.size
    if n < 2 or float(np.linalg.norm(need)) < o.min_rotation_rad:
        return None
    pairs = list(combinations(range(n), 2))
    ro = rrt_options or RRTConnectOptions()
    trees = (JointTree(start, np.atleast_1d(att_start)), JointTree(goal, np.atleast_1d(att_goal)))
    for count in o.tree_vertices:  # grown further when no station of a round passes
        for tree in trees:
            _explore(check, tree, rng, count, ro)
        cands = _candidates(trees, rng, o, avoid or [])
        held: dict[tuple[int, int], bool] = {}  # station → whether it holds the rough sweep
        tried = 0
        for cand in cands:
            key = (cand.side, cand.iv)
            if key not in held:
                held[key] = _holds_turn(check, trees, cand, o)
            if not held[key]:
                continue
            seed = _via_station(check, trees, att_start, cand, pairs, o)
            if seed is not None:
                return seed
            tried += 1
            if tried >= o.max_candidates:
                break
    return None


def _holds_turn(check: EdgeChecker, trees: tuple[JointTree, JointTree], cand: _Candidate,
                o: LoopOptions) -> bool:
    """Whether the station is free on the rough sweep from its own attitude to the other's.

    The attitude the joining edge gives the station differs from the other vertex's by that
    short edge's turn only: a station that fails even this coarse sweep is skipped before
    its edge is checked.
    """
    own, other = trees[cand.side], trees[1 - cand.side]
    return _sweep_free(check, own.theta[cand.iv], own.att[cand.iv], other.att[cand.iw],
                       2.0 * o.sweep_step_rad)


def _path_lengths(tree: JointTree) -> FloatArray:
    """Joint path length (rad) from the root to every vertex of a tree."""
    theta = np.asarray(tree.theta)
    out = np.zeros(theta.shape[0])
    for i in range(1, theta.shape[0]):  # parents come before their children
        p = tree.parent[i]
        out[i] = out[p] + float(np.linalg.norm(theta[i] - theta[p]))
    return out


def _candidates(trees: tuple[JointTree, JointTree], rng: np.random.Generator,
                o: LoopOptions, avoid: list[FloatArray]) -> list[_Candidate]:
    """Stations (vertices of either tree, the roots among them) with their joining vertices.

    Ranked by the joint path length start → station → goal; the loops' length is not known
    before the station's attitudes are, and the checks of :func:`_via_station` decide.
    """
    out: list[_Candidate] = []
    theta = [np.asarray(t.theta) for t in trees]
    length = [_path_lengths(t) for t in trees]
    for side in (0, 1):
        own, other = theta[side], theta[1 - side]
        k = min(own.shape[0] - 1, o.n_stations - 1)
        picks = np.concatenate([[0], 1 + rng.choice(own.shape[0] - 1, size=k, replace=False)])
        for iv in picks.astype(int):
            z = own[iv]
            if any(float(np.linalg.norm(z - a)) < 0.3 for a in avoid):
                continue
            d = np.linalg.norm(other - z, axis=1)
            for iw in np.argsort(d, kind="stable")[: o.nearest]:
                cost = float(length[side][iv] + d[iw] + length[1 - side][iw])
                out.append(_Candidate(cost, side, int(iv), int(iw)))
    out.sort(key=lambda c: (c.cost, c.side, c.iv, c.iw))
    return out


def _explore(check: EdgeChecker, tree: JointTree, rng: np.random.Generator, count: int,
             o: RRTConnectOptions) -> None:
    """Grow a tree towards uniform samples to ``count`` vertices (4 × count tries at most)."""
    for _ in range(4 * count):
        if len(tree.theta) >= count:
            break
        extend(tree, rng.uniform(check.lo, check.hi), o.step_rad, check)


def _sweep_free(check: EdgeChecker, z: FloatArray, a1: FloatArray, a2: FloatArray,
                step: float) -> bool:
    """Whether the arm held at z (or at each row of z (k, n)) is free on the sweep a1 → a2.

    The sweep is a grid of attitude steps ≤ ``step``. Loops at a station turn the base from
    a1 to a2 while the arm stays near z: a station (or a loop's corner) that collides
    somewhere on that sweep cannot hold them.
    """
    kind = check.kind
    e1, e2 = kind.element(a1), kind.element(a2)
    angle = float(np.linalg.norm(kind.between(e1, e2)))
    m = max(2, int(np.ceil(angle / step)) + 1)
    att = np.stack([kind.interpolate(e1, e2, t) for t in np.linspace(0.0, 1.0, m)])
    pts = np.atleast_2d(z)
    th = np.repeat(pts, m, axis=0)
    att = np.tile(att, (pts.shape[0],) + (1,) * (att.ndim - 1))
    q = place_along(check.chaser, check.kin, th, att, check.r_cm).q
    check.checks += th.shape[0]
    return not bool(np.any(check.collides(q)))


def _via_station(check: EdgeChecker, trees: tuple[JointTree, JointTree], att_start: FloatArray,
                 cand: _Candidate, pairs: list[tuple[int, int]], o: LoopOptions
                 ) -> LoopSeed | None:
    """Legs to the station, loops there, the edge to the other tree, all checked; or None.

    The station z is vertex ``iv`` of tree ``side``; the edge joins it to vertex ``iw`` of the
    other tree, followed from that vertex's attitude (tree B's attitudes are those a path to
    the goal arrives with when followed forwards). The loops turn the base from the attitude
    the path start → z arrives with (a1) to the one the path z → goal must leave with (a2).
    """
    own, other = trees[cand.side], trees[1 - cand.side]
    z = own.theta[cand.iv]
    free, via = check.edge(other.theta[cand.iw], z, other.att[cand.iw])
    if not free:
        return None
    a1, a2 = (own.att[cand.iv], via) if cand.side == 0 else (via, own.att[cand.iv])
    kind = check.kind
    turn = kind.between(kind.element(a1), kind.element(a2))
    if not _sweep_free(check, z, a1, a2, o.sweep_step_rad):
        return None
    ta, tb = trees
    if cand.side == 0:
        leg1 = np.vstack(ta.path(cand.iv)[::-1])
        leg2 = np.vstack(tb.path(cand.iw))
    else:
        leg1 = np.vstack(ta.path(cand.iw)[::-1] + [z])
        leg2 = np.vstack(tb.path(cand.iv))
    if float(np.linalg.norm(turn)) < o.min_rotation_rad:  # the legs meet the attitude already
        loops, count = z[None], 0
    else:
        found = _free_loops(check, z, turn, a1, a2, pairs, o)
        if found is None:
            return None
        loops, count = found
    path = np.vstack([leg1, loops[1:], leg2[1:]])
    free, _ = check.path(densify(path, check.edge_step), np.atleast_1d(att_start))
    if not free:
        return None
    return LoopSeed(path, count, np.asarray(z, dtype=float))


def _free_loops(check: EdgeChecker, z: FloatArray, turn: FloatArray, a1: FloatArray,
                a2: FloatArray, pairs: list[tuple[int, int]], o: LoopOptions
                ) -> tuple[FloatArray, int] | None:
    """The shortest loops at z (over the shapes) that turn the base a1 → a2 (``turn``), free.

    Loop sets are tried shortest first; one whose corners collide somewhere on the sweep
    a1 → a2 is passed over cheaply, the others are checked from a1 with the attitudes they
    produce (``loop_checks`` of them at most).
    """
    solved = [s for s in _solve_shapes(check, z, _shapes(o, len(pairs)), pairs, turn, o)
              if s is not None]
    solved.sort(key=lambda s: float(np.sum(np.linalg.norm(np.diff(s[0], axis=0), axis=1))))
    checked = 0
    for loops, count in solved:
        corners = loops[1 : o.points_per_loop + 1 : max(1, o.points_per_loop // 8)]
        if not _sweep_free(check, corners, a1, a2, 2.0 * o.sweep_step_rad):
            continue  # a corner of the loop is hit somewhere on the turn: the loops would be
        if check.path(densify(loops, check.edge_step), a1)[0]:
            return loops, count
        checked += 1
        if checked >= o.loop_checks:
            break
    return None



@dataclass(frozen=True)
class LoopShape:
    """An ellipse through the station in a joint pair's (θi, θj) plane.

    Attributes:
        r_i, r_j: semi-axes along θi and θj (rad).
        placement: where its centre is: 0 / 1 at z ∓ r_i·e_i, 2 / 3 at z ∓ r_j·e_j (so that a
            station near a joint limit or an obstacle has loops on its free side).
    """

    r_i: float
    r_j: float
    placement: int = 0


def _shapes(o: LoopOptions, n_pairs: int) -> list[LoopShape]:
    """The loop shapes tried at a station: every ellipse of the radii (circles in 3D).

    One joint pair (a planar two-link arm) has only its shape to turn the base with; with
    several pairs the programme combines planes, and circles keep the batch small.
    """
    radii = o.radii
    if n_pairs <= 3:
        return [LoopShape(a, b, p) for a in radii for b in radii for p in range(4)]
    return [LoopShape(a, a, p) for a in radii for p in range(4)]


def _ellipses(z: FloatArray, shape: LoopShape, pairs: list[tuple[int, int]], m: int,
              scale: FloatArray | None = None, orientation: FloatArray | None = None
              ) -> FloatArray:
    """(P, m + 1, n): per pair (i, j) the ellipse ``shape`` through z, from z to z.

    Args:
        z: the station (rad).
        shape: the ellipse.
        pairs: joint pairs, one ellipse each.
        m: polygon corners.
        scale: per pair, a factor on both semi-axes (default 1).
        orientation: per pair, +1 or −1 (the ellipse run backwards: the opposite turn).
    """
    s = 2.0 * np.pi * np.linspace(0.0, 1.0, m + 1)
    sc = np.ones(len(pairs)) if scale is None else scale
    sign = np.ones(len(pairs)) if orientation is None else orientation
    side = -1.0 if shape.placement in (0, 2) else 1.0
    out = np.tile(z, (len(pairs), m + 1, 1))
    for p, (i, j) in enumerate(pairs):
        ri, rj = shape.r_i * sc[p], shape.r_j * sc[p]
        if shape.placement < 2:
            out[p, :, i] -= side * ri * (np.cos(s) - 1.0)
            out[p, :, j] += sign[p] * rj * np.sin(s)
        else:
            out[p, :, j] -= side * rj * (np.cos(s) - 1.0)
            out[p, :, i] += sign[p] * ri * np.sin(s)
    return out


def _circles(z: FloatArray, radius: FloatArray, pairs: list[tuple[int, int]], m: int,
             orientation: FloatArray | None = None) -> FloatArray:
    """(P, m + 1, n): per pair (i, j) a circle through z centred at z − radius·e_i."""
    return _ellipses(z, LoopShape(1.0, 1.0, 0), pairs, m, np.asarray(radius, dtype=float),
                     orientation)


def _rotations(check: EdgeChecker, paths: FloatArray) -> FloatArray:
    """Rotation vectors (B, d) of batched joint paths (B, m, n) followed from the identity."""
    kind = check.kind
    return kind.log(final_attitude(check.kin, paths, kind.identity()))


def _solve_loops(check: EdgeChecker, z: FloatArray, shape: LoopShape | float,
                 pairs: list[tuple[int, int]], need: FloatArray, o: LoopOptions
                 ) -> tuple[FloatArray, int] | None:
    """Loops of one shape through z whose rotations add up to ``need`` (first order), or None.

    ``shape``: a :class:`LoopShape`, or a radius (the circle centred at z − radius·e_i).
    Returns the waypoints z → loops → z and the number of loops.
    """
    if not isinstance(shape, LoopShape):
        shape = LoopShape(float(shape), float(shape), 0)
    return _solve_shapes(check, z, [shape], pairs, need, o)[0]


def _solve_shapes(check: EdgeChecker, z: FloatArray, shapes: list[LoopShape],
                  pairs: list[tuple[int, int]], need: FloatArray, o: LoopOptions
                  ) -> list[tuple[FloatArray, int] | None]:
    """:func:`_solve_loops` for several shapes, their rotations integrated in one batch."""
    lo, hi = check.lo + 0.02, check.hi - 0.02
    m = o.points_per_loop
    loops = [_ellipses(z, shape, pairs, m) for shape in shapes]
    inside = [np.flatnonzero(np.all((lp >= lo) & (lp <= hi), axis=(1, 2))).astype(np.int64)
              for lp in loops]
    batch = [lp[use] for lp, use in zip(loops, inside, strict=True) if use.size]
    rots = iter(np.split(_rotations(check, np.concatenate(batch)),
                         np.cumsum([b.shape[0] for b in batch])[:-1]) if batch else [])
    out: list[tuple[FloatArray, int] | None] = []
    for shape, use in zip(shapes, inside, strict=True):
        out.append(_combine(z, shape, pairs, use, next(rots), need, o) if use.size else None)
    return out


def _combine(z: FloatArray, shape: LoopShape, pairs: list[tuple[int, int]], use: IntArray,
             rot: FloatArray, need: FloatArray, o: LoopOptions) -> tuple[FloatArray, int] | None:
    """The fewest loops of the pairs ``use`` (rotations ``rot`` each) that turn by ``need``."""
    rot = rot.copy()
    rot[np.linalg.norm(rot, axis=1) < o.min_rotation_rad] = 0.0
    A = np.hstack([rot.T, -rot.T])
    c = _fewest_circles(A, np.asarray(need, dtype=float), o.fit_tolerance)
    if c is None:
        return None
    P = use.size
    signed = c[:P] - c[P:]
    counts = np.ceil(np.abs(signed) - 1e-9)
    if counts.sum() == 0 or counts.sum() > o.max_circles:
        return None
    parts = [z[None]]
    for p in np.flatnonzero(counts):
        one = _ellipses(z, shape, [pairs[use[p]]], o.points_per_loop,
                        np.array([np.sqrt(abs(signed[p]) / counts[p])]),
                        np.array([np.sign(signed[p])]))[0]
        parts += [one[1:]] * int(counts[p])
    return np.vstack(parts), int(counts.sum())


def straight_path_need(chaser: ChaserModel, start: FloatArray, att_start: FloatArray,
                       goal: FloatArray, att_goal: FloatArray) -> FloatArray:
    """Rotation (body frame at the goal joints) the straight joint path leaves undone."""
    kind = chaser.kind
    end = straight_path_attitude(chaser, start, goal, att_start)
    return kind.between(kind.element(end), kind.element(np.asarray(att_goal, dtype=float)))


def _fewest_circles(A: FloatArray, need: FloatArray, tolerance: float) -> FloatArray | None:
    """Circle counts c ≥ 0 with A·c = need and the fewest circles Σc, else NNLS.

    The programme prefers the pairs that turn the base most per circle; when ``need`` is out
    of reach of the columns, the least-squares fit is used if its residual is within
    ``tolerance`` of |need|. A programme of one row (a rotation of one degree of freedom) is
    solved in closed form (:func:`_fewest_circles_one_row`).
    """
    if A.shape[0] == 1:
        return _fewest_circles_one_row(A[0], float(need[0]))
    lp = linprog(np.ones(A.shape[1]), A_eq=A, b_eq=need, bounds=(0.0, None), method="highs")
    if lp.status == 0:
        return np.asarray(lp.x)
    c, res = nnls(A, need)
    return c if res <= tolerance * float(np.linalg.norm(need)) else None


def _fewest_circles_one_row(a: FloatArray, need: float) -> FloatArray | None:
    """The optimum of min Σc, a·c = need, c ≥ 0: the column that turns the right way most.

    Every circle count costs the same, so all of ``need`` goes to the column with the largest
    gain a_k·sign(need); None when no column turns that way (the programme is infeasible, and
    the least-squares fit c = 0 leaves all of it).
    """
    gain = a * np.sign(need)
    c = np.zeros(a.size)
    k = int(np.argmax(gain))
    if gain[k] > 0.0:
        c[k] = abs(need) / gain[k]
        return c
    return None
