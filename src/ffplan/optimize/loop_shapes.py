"""Closed joint loops through a station and the base rotations they produce.

With zero momentum a closed loop in joint space turns the base by a rotation that depends only
on the loop (the holonomy of the momentum map). :func:`_solve_shapes` builds, for each loop
shape (an ellipse through the station in a joint pair's plane), the fewest loops whose
rotations add up to a needed one (a linear programme over both orientations of each pair; a
reversed loop turns the base back). :mod:`.loops` chooses the station and checks the loops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog, nnls

from ffplan._types import FloatArray, IntArray
from ffplan.optimize.edges import EdgeChecker
from ffplan.simulation.replay import final_attitude


@dataclass(frozen=True)
class LoopEnds:
    """The ends of a cyclic seed and the turn it must add.

    Attributes:
        start: start joints (rad).
        att_start: start attitude, yaw (1,) or quaternion (4,).
        goal: goal joints (rad).
        att_goal: goal attitude.
        need: the rotation a plain path leaves undone (body-frame rotation vector (3,) or
            yaw (1,)); the loops are solved for what the legs leave at their station.
    """

    start: FloatArray
    att_start: FloatArray
    goal: FloatArray
    att_goal: FloatArray
    need: FloatArray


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
        compare: stations that pass, of one round, compared before the shortest path of
            them is returned (1: the first; on planar_turn_180 seed 1, four compared gave
            shorter seeds that the optimiser then missed by a clearance, the first passed).
        compare_large, compare_above_variables: stations compared when the best seed found
            would give the optimiser more than ``compare_above_variables`` variables (joints ×
            (``points_per_circle`` × circles + 8)); the seed with the fewest is kept.
        points_per_circle: free spline control points per joint a circle needs.
        loop_checks: loop sets (the shortest first, whose corners pass the sweep) checked
            for collision along their own attitudes at one station.
        rank_stations: stations with loops, drawn at random among those that hold the coarse sweep,
            whose loops are estimated before any is checked: they are tried first, shortest
            legs + loops first (the loops, not the legs, are most of a seed's length: on
            planar_turn_90 the shortest legs leave room only for ~50 small circles, stations
            a few radians further for 2–4 large ones).
        rank_radii: loop semi-axes of that estimate (a subset of ``radii``, to keep it cheap).
        rank_draws: stations drawn at most for those estimates: the draws stop at
            ``rank_stations`` stations with loops, or after this many.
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
    compare: int = 1
    compare_large: int = 4
    compare_above_variables: int = 600
    points_per_circle: int = 7
    rank_stations: int = 32
    rank_draws: int = 128
    rank_radii: tuple[float, ...] = (0.3, 0.6, 1.0, 1.5, 2.0)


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


def _shapes(radii: tuple[float, ...], n_pairs: int) -> list[LoopShape]:
    """The loop shapes tried at a station: every ellipse of the radii (circles in 3D).

    One joint pair (a planar two-link arm) has only its shape to turn the base with; with
    several pairs the programme combines planes, and circles keep the batch small.
    """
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
