"""Cyclic seeds: closed joint loops that turn the base, at a station between start and goal.

With zero momentum a closed loop in joint space turns the base by a rotation that depends only
on the loop (the holonomy of the momentum map: Vafa & Dubowsky 1990, Nakamura & Mukherjee
1991), and repeated loops add up to large reorientations. A two-link planar arm turns its
satellite only this way; a large turn (90°) needs loops well away from the straight or tree
paths, where the swept arm clears the obstacles at every attitude the loops pass through.

:func:`loop_seed` builds the path start → station → loops → (edge) → goal:

1. two exploration trees in joint space (attitude-consistent, as in RRT-Connect's): tree A
   from the start attitude, tree B from the goal attitude (a path of B followed backwards
   arrives exactly at the goal attitude from the attitude its vertex carries);
2. stations are vertices of either tree, each joined to one of the nearest vertices of the
   other by a straight edge; the edge gives the station the attitude that the path on to the
   goal must leave it with, so the loops there turn the base from a1 (what the path from the
   start arrives with) to a2, and their number is a result of that turn, not a setting;
3. in order of leg length, a station is kept only if the arm held there is free on the whole
   sweep a1 → a2 (loops at a station sweep the arm round the system's centre of mass: they go
   where it clears every obstacle at every attitude of the turn); the loops of every shape
   (:mod:`.loop_shapes`: ellipses of many sizes on each side of the station) are solved for
   a1 → a2, the shortest whose corners also clear the sweep are checked from a1 with the
   attitudes they produce, and the whole path, followed from the start, is checked with coal.

Every budget is counted (tree vertices per round, stations per round, loop sets per station,
circles per seed): the same input gives the same seed.

The optimiser polishes the remaining residual: loop rotations add up only to first order.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ffplan._types import FloatArray
from ffplan.optimize.edges import EdgeChecker, JointTree
from ffplan.optimize.gap import straight_path_attitude
from ffplan.optimize.loop_shapes import LoopEnds, LoopOptions, LoopShape, _shapes, _solve_shapes
from ffplan.planning.rrt_connect import RRTConnectOptions, densify, extend
from ffplan.robot.chaser import ChaserModel
from ffplan.simulation.replay import place_along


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


def loop_seed(check: EdgeChecker, ends: LoopEnds, rng: np.random.Generator,
              options: LoopOptions | None = None,
              rrt_options: RRTConnectOptions | None = None,
              avoid: list[FloatArray] | None = None) -> LoopSeed | None:
    """A collision-free path start → goal with loops that turn the base, or None.

    Args:
        check: edge checker of the scene (with the planning margin).
        ends: start, goal and the turn to add.
        rng: draws the stations and grows the trees.
        options: settings.
        rrt_options: settings of the legs.
        avoid: stations of earlier seeds (joints): a station within 0.3 rad of one is skipped,
            so that the next seed is a different way.
    """
    o = options or LoopOptions()
    start, att_start, goal, att_goal, need = (ends.start, ends.att_start, ends.goal,
                                              ends.att_goal, ends.need)
    n = start.size
    if n < 2 or float(np.linalg.norm(need)) < o.min_rotation_rad:
        return None
    pairs = list(combinations(range(n), 2))
    ro = rrt_options or RRTConnectOptions()
    trees = (JointTree(start, np.atleast_1d(att_start)), JointTree(goal, np.atleast_1d(att_goal)))
    for count in o.tree_vertices:  # grown further when no station of a round passes
        for tree in trees:
            _explore(check, tree, rng, count, ro)
        held: dict[tuple[int, int], bool] = {}  # station → whether it holds the rough sweep
        cands = _ranked(check, trees, _candidates(trees, rng, o, avoid or []), pairs, o, rng,
                        held)
        found: list[LoopSeed] = []
        passed: set[tuple[int, int]] = set()
        tried = 0
        for cand in cands:
            key = (cand.side, cand.iv)
            if key not in held:
                held[key] = _holds_turn(check, trees, cand, o)
            if not held[key]:
                continue
            if found and key in passed:  # compared with other stations, not its own edges
                continue
            seed = _via_station(check, trees, att_start, cand, pairs, o)
            if seed is not None:
                found.append(seed)
                passed.add(key)
                if len(found) >= _to_compare(found, n, o):
                    break
            tried += 1
            if tried >= o.max_candidates:
                break
        if found:  # the fewest optimiser variables, then the shortest path
            return min(found, key=lambda f: (_variables(f.loops, n, o), _length(f.waypoints)))
    return None


def _variables(circles: int, n: int, o: LoopOptions) -> int:
    """The optimiser's variables for a seed of ``circles`` circles (0 when they are few)."""
    v = n * (o.points_per_circle * circles + 8)
    return v if v > o.compare_above_variables else 0


def _to_compare(found: list[LoopSeed], n: int, o: LoopOptions) -> int:
    """Passing stations to compare before the choice: more while the best is a large QP.

    A QP's setup grows with the cube of its variables: a seed above
    ``compare_above_variables`` is compared with up to ``compare_large`` − 1 more stations.
    """
    best = min(_variables(f.loops, n, o) for f in found)
    return o.compare if best == 0 else max(o.compare, o.compare_large)


def _length(path: FloatArray) -> float:
    """Joint path length (rad) of a waypoint path."""
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))


def _ranked(check: EdgeChecker, trees: tuple[JointTree, JointTree], cands: list[_Candidate],
            pairs: list[tuple[int, int]], o: LoopOptions, rng: np.random.Generator,
            held: dict[tuple[int, int], bool]) -> list[_Candidate]:
    """The candidates in the order their stations are tried.

    First the stations whose loops were estimated (``rank_stations`` of them, drawn at random
    among those that hold the coarse sweep), by the joint path length of legs + loops; then
    the others by leg length, and last those drawn whose estimate found no loops (the
    estimate's shapes are fewer than the full check's, so they are not dropped). The estimate
    takes the turn a1 → a2 from the joining vertex's attitude (the edge's own short turn left
    out) and the shortest loop set, over the ``rank_radii`` shapes, whose corners clear the
    coarse sweep. ``held`` records the coarse sweeps done.
    """
    stations: dict[tuple[int, int], list[_Candidate]] = {}
    for cand in cands:  # cost order within a station
        stations.setdefault((cand.side, cand.iv), []).append(cand)
    keys = list(stations)
    estimate: dict[tuple[int, int], float] = {}
    shapes = _shapes(o.rank_radii, len(pairs))
    drawn = with_loops = 0
    for i in rng.permutation(len(keys)):
        if with_loops >= o.rank_stations or drawn >= o.rank_draws:
            break
        drawn += 1
        key = keys[int(i)]
        first = stations[key][0]
        held[key] = _holds_turn(check, trees, first, o)
        if not held[key]:
            continue
        own, other = trees[first.side], trees[1 - first.side]
        a1, a2 = own.att[first.iv], other.att[first.iw]
        if first.side == 1:
            a1, a2 = a2, a1
        kind = check.kind
        if float(np.linalg.norm(kind.between(kind.element(a1), kind.element(a2)))) \
                < o.min_rotation_rad:  # the legs meet the attitude already: no loops
            estimate[key] = first.cost
            with_loops += 1
            continue
        loops = next(_loop_sets(check, own.theta[first.iv], a1, a2, pairs, shapes, o), None)
        estimate[key] = first.cost + (_length(loops[0]) if loops is not None else np.inf)
        with_loops += loops is not None
    first_keys = sorted((k for k in estimate if np.isfinite(estimate[k])),
                        key=lambda k: (estimate[k], k))
    rest = [c for c in cands if (c.side, c.iv) not in estimate]
    last = [c for c in cands if not np.isfinite(estimate.get((c.side, c.iv), 0.0))]
    return [c for k in first_keys for c in stations[k]] + rest + last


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
    return not bool(np.any(check.collides(q, th)))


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
        found = _free_loops(check, z, a1, a2, pairs, o)
        if found is None:
            return None
        loops, count = found
    path = np.vstack([leg1, loops[1:], leg2[1:]])
    free, _ = check.path(densify(path, check.edge_step), np.atleast_1d(att_start))
    if not free:
        return None
    return LoopSeed(path, count, np.asarray(z, dtype=float))


def _free_loops(check: EdgeChecker, z: FloatArray, a1: FloatArray, a2: FloatArray,
                pairs: list[tuple[int, int]], o: LoopOptions) -> tuple[FloatArray, int] | None:
    """The shortest loops at z (over the shapes) that turn the base a1 → a2, free.

    The loop sets of :func:`_loop_sets` are checked from a1 with the attitudes they produce
    (``loop_checks`` of them at most).
    """
    for checked, (loops, count) in enumerate(
            _loop_sets(check, z, a1, a2, pairs, _shapes(o.radii, len(pairs)), o)):
        if checked >= o.loop_checks:
            break
        if check.path(densify(loops, check.edge_step), a1)[0]:
            return loops, count
    return None


def _loop_sets(check: EdgeChecker, z: FloatArray, a1: FloatArray, a2: FloatArray,
               pairs: list[tuple[int, int]], shapes: list[LoopShape], o: LoopOptions
               ) -> Iterator[tuple[FloatArray, int]]:
    """Loop sets at z, one per shape, that turn the base a1 → a2: shortest first.

    A set one of whose corners collides somewhere on the sweep a1 → a2 is passed over
    cheaply: the loops would swing that corner through the obstacle.
    """
    kind = check.kind
    turn = kind.between(kind.element(a1), kind.element(a2))
    solved = [s for s in _solve_shapes(check, z, shapes, pairs, turn, o) if s is not None]
    solved.sort(key=lambda s: _length(s[0]))
    for loops, count in solved:
        corners = loops[1 : o.points_per_loop + 1 : max(1, o.points_per_loop // 8)]
        if _sweep_free(check, corners, a1, a2, 2.0 * o.sweep_step_rad):
            yield loops, count


def straight_path_need(chaser: ChaserModel, start: FloatArray, att_start: FloatArray,
                       goal: FloatArray, att_goal: FloatArray) -> FloatArray:
    """Rotation (body frame at the goal joints) the straight joint path leaves undone."""
    kind = chaser.kind
    end = straight_path_attitude(chaser, start, goal, att_start)
    return kind.between(kind.element(end), kind.element(np.asarray(att_goal, dtype=float)))
