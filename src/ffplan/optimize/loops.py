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

from ffplan._types import FloatArray
from ffplan.optimize.gap import straight_path_attitude
from ffplan.optimize.seeds import (
    EdgeChecker,
    JointTree,
    RRTConnectOptions,
    connect,
    densify,
    extend,
)
from ffplan.robot.chaser import ChaserModel
from ffplan.simulation.replay import final_attitude


@dataclass(frozen=True)
class LoopOptions:
    """Settings of :func:`loop_seed`.

    Attributes:
        n_stations: loop stations: half drawn from the exploration trees' vertices, half
            uniformly within the joint limits.
        radii: loop radii tried (rad).
        points_per_loop: polygon corners of one circle.
        max_loops: most circles in one seed.
        max_stations: stations joined to the trees before giving up.
        tree_vertices: vertices each exploration tree grows to before the stations are tried,
            round by round (the next round when no station joins both trees).
        nearest: nearest vertices of a tree tried for a direct edge to a station.
        min_rotation_rad: circles that turn the base less than this are not used.
        fit_tolerance: largest residual of the loop combination, relative to the rotation.
    """

    n_stations: int = 128
    radii: tuple[float, ...] = (0.3, 0.6, 0.9, 1.2)
    points_per_loop: int = 48
    max_loops: int = 8
    max_stations: int = 16
    tree_vertices: tuple[int, ...] = (300, 1000)
    nearest: int = 6
    min_rotation_rad: float = 2e-3
    fit_tolerance: float = 0.25


@dataclass(frozen=True)
class LoopSeed:
    """A cyclic seed: waypoints (m, n) start → goal and the number of circles in it."""

    waypoints: FloatArray
    loops: int
    station: FloatArray


@dataclass(frozen=True)
class _Station:
    cost: float  # length of the loops for the straight path's need, plus |z − start| + |z − goal|
    z: FloatArray
    rho: float


def loop_seed(check: EdgeChecker, start: FloatArray, att_start: FloatArray,
              goal: FloatArray, att_goal: FloatArray, need: FloatArray,
              rng: np.random.Generator, options: LoopOptions | None = None,
              rrt_options: RRTConnectOptions | None = None) -> LoopSeed | None:
    """A collision-free path start → goal with loops that turn the base, or None.

    Args:
        check: edge checker of the scene (with the planning margin).
        start: start joints (rad).
        att_start: start attitude, yaw (1,) or quaternion (4,).
        goal: goal joints (rad).
        att_goal: goal attitude.
        need: the rotation a plain path leaves undone (body-frame rotation vector (3,) or yaw
            (1,)): it ranks the stations; the loops are solved for what the legs leave.
        rng: draws the stations and the legs.
        options: settings.
        rrt_options: settings of the legs.
    """
    o = options or LoopOptions()
    n = start.size
    if n < 2 or float(np.linalg.norm(need)) < o.min_rotation_rad:
        return None
    pairs = list(combinations(range(n), 2))
    ro = rrt_options or RRTConnectOptions()
    trees = (JointTree(start, np.atleast_1d(att_start)), JointTree(goal, np.atleast_1d(att_goal)))
    for count in o.tree_vertices:  # grown further when no station joins both
        for tree in trees:
            _explore(check, tree, rng, count, ro)
        for st in _stations(check, trees, start, goal, need, pairs, rng, o):
            seed = _via_station(check, trees, att_start, st, pairs, o, ro)
            if seed is not None:
                return seed
    return None


def _stations(check: EdgeChecker, trees: tuple[JointTree, JointTree], start: FloatArray,
              goal: FloatArray, need: FloatArray, pairs: list[tuple[int, int]],
              rng: np.random.Generator, o: LoopOptions) -> list[_Station]:
    """The cheapest ``max_stations`` stations: tree vertices and uniform draws, with loops."""
    grown = np.vstack([np.asarray(t.theta) for t in trees])
    pick = rng.choice(grown.shape[0], size=min(grown.shape[0], o.n_stations // 2),
                      replace=False)
    drawn = rng.uniform(check.lo + 0.02, check.hi - 0.02,
                        size=(o.n_stations // 2, start.size))
    stations = []
    for z in np.vstack([grown[pick], drawn]):
        for rho in o.radii:
            solved = _solve_loops(check, z, rho, pairs, need, o)
            if solved is not None:
                cost = (float(np.sum(np.linalg.norm(np.diff(solved[0], axis=0), axis=1)))
                        + float(np.linalg.norm(z - start) + np.linalg.norm(z - goal)))
                stations.append(_Station(cost, z, rho))
    stations.sort(key=lambda s: s.cost)
    return stations[: o.max_stations]


def _explore(check: EdgeChecker, tree: JointTree, rng: np.random.Generator, count: int,
             o: RRTConnectOptions) -> None:
    """Grow a tree towards uniform samples to ``count`` vertices (4 × count tries at most)."""
    for _ in range(4 * count):
        if len(tree.theta) >= count:
            break
        extend(tree, rng.uniform(check.lo, check.hi), o.step_rad, check)


def _join(check: EdgeChecker, tree: JointTree, z: FloatArray, o: LoopOptions,
          ro: RRTConnectOptions) -> int | None:
    """Index of a vertex of ``tree`` at z (added: a free edge from a near vertex, or greedy)."""
    d = np.linalg.norm(np.asarray(tree.theta) - z, axis=1)
    for i in np.argsort(d)[: o.nearest]:
        free, att = check.edge(tree.theta[i], z, tree.att[i])
        if free:
            tree.theta.append(np.asarray(z, dtype=float))
            tree.att.append(att)
            tree.parent.append(int(i))
            return len(tree.theta) - 1
    return connect(tree, z, ro.step_rad, check)


def _via_station(check: EdgeChecker, trees: tuple[JointTree, JointTree], att_start: FloatArray,
                 st: _Station, pairs: list[tuple[int, int]], o: LoopOptions,
                 ro: RRTConnectOptions) -> LoopSeed | None:
    """Legs start → z (tree A) and z → goal (tree B reversed), loops between them, checked."""
    ta, tb = trees
    ia = _join(check, ta, st.z, o, ro)
    ib = _join(check, tb, st.z, o, ro) if ia is not None else None
    if ia is None or ib is None:
        return None
    a1, a2 = ta.att[ia], tb.att[ib]
    kind = check.kind
    solved = _solve_loops(check, st.z, st.rho, pairs, kind.between(kind.element(a1),
                                                                   kind.element(a2)), o)
    if solved is None or not check.path(densify(solved[0], check.edge_step), a1)[0]:
        return None
    loops, count = solved
    leg1 = np.vstack(ta.path(ia)[::-1])
    leg2 = np.vstack(tb.path(ib))
    path = np.vstack([leg1, loops[1:], leg2[1:]])
    free, _ = check.path(densify(path, check.edge_step), np.atleast_1d(att_start))
    if not free:
        return None
    return LoopSeed(path, count, st.z)


def _circles(z: FloatArray, radius: FloatArray, pairs: list[tuple[int, int]], m: int,
             orientation: FloatArray | None = None) -> FloatArray:
    """(P, m + 1, n): per pair (i, j) a circle through z in the (θi, θj) plane, from z to z."""
    s = 2.0 * np.pi * np.linspace(0.0, 1.0, m + 1)
    sign = np.ones(len(pairs)) if orientation is None else orientation
    out = np.tile(z, (len(pairs), m + 1, 1))
    for p, (i, j) in enumerate(pairs):
        out[p, :, i] += radius[p] * (np.cos(s) - 1.0)
        out[p, :, j] += sign[p] * radius[p] * np.sin(s)
    return out


def _rotations(check: EdgeChecker, paths: FloatArray) -> FloatArray:
    """Rotation vectors (B, d) of batched joint paths (B, m, n) followed from the identity."""
    kind = check.kind
    return kind.log(final_attitude(check.kin, paths, kind.identity()))


def _solve_loops(check: EdgeChecker, z: FloatArray, rho: float,
                 pairs: list[tuple[int, int]], need: FloatArray, o: LoopOptions
                 ) -> tuple[FloatArray, int] | None:
    """Circles through z whose rotations add up to ``need`` (first order), or None.

    Returns the waypoints z → circles → z and the number of circles.
    """
    lo, hi = check.lo + 0.02, check.hi - 0.02
    m = o.points_per_loop
    circles = _circles(z, np.full(len(pairs), rho), pairs, m)
    inside = np.all((circles >= lo) & (circles <= hi), axis=(1, 2))
    if not np.any(inside):
        return None
    use = np.flatnonzero(inside)
    rot = _rotations(check, circles[use])
    rot[np.linalg.norm(rot, axis=1) < o.min_rotation_rad] = 0.0
    A = np.hstack([rot.T, -rot.T])
    c = _fewest_circles(A, np.asarray(need, dtype=float), o.fit_tolerance)
    if c is None:
        return None
    P = use.size
    signed = c[:P] - c[P:]
    counts = np.ceil(np.abs(signed) - 1e-9)
    if counts.sum() == 0 or counts.sum() > o.max_loops:
        return None
    parts = [z[None]]
    for p in np.flatnonzero(counts):
        radius = rho * np.sqrt(abs(signed[p]) / counts[p])
        circle = _circles(z, np.array([radius]), [pairs[use[p]]], m,
                          np.array([np.sign(signed[p])]))[0]
        parts += [circle[1:]] * int(counts[p])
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
