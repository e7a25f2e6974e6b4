"""EXTEND_TREE (Algorithm 2), batched: what the bi-directional and the one-tree RRT share.

An extension of a vertex towards a goal propagates every candidate control, drops candidates
that violate the constraints, and keeps the one closest to the goal. Many extensions are
propagated in one batched call (:func:`propagate_unexpanded`); validity is checked lazily
(:func:`choose_candidates`); the picks are added to the tree (:func:`extend`).
"""

from __future__ import annotations

import time

import numpy as np

from ffplan._types import BoolArray, FloatArray, IntArray
from ffplan.planning import _choose_kernel as _choose
from ffplan.planning.expansions import split
from ffplan.planning.planner import Timings
from ffplan.planning.roles import PlanningSystem, ValidityChecker
from ffplan.planning.tree import Tree


def propagate_unexpanded(
    system: PlanningSystem, segments: list[tuple[Tree, IntArray, float]],
    rng: np.random.Generator,
) -> list[tuple[FloatArray, FloatArray, IntArray]]:
    """Candidates of every (tree, nearest vertices, time direction) segment in one call.

    The controls are drawn once for all rows (from ``rng``, the planner's generator, when the
    control set draws a random subset). Only what no earlier extension propagated is
    propagated, each expansion once (:mod:`ffplan.planning.expansions`: a candidate is a
    function of its vertex, control and direction, so the stored one is what propagating it
    again would give, bit for bit); a vertex is never expanded twice with the same control,
    and those candidates come back as NaN rows.

    Returns:
        per segment, candidates (rows, k, dim), their controls (rows, k, control_dim) and
        their expansion keys (rows, k).
    """
    total = sum(len(near) for _, near, _ in segments)
    controls = np.asarray(system.draw_controls(rng, total))
    parts, todo, row = [], [], 0
    for tree, near, direction in segments:
        ctrl = controls[row : row + len(near)]
        row += len(near)
        keys = tree.expansions.keys(near, ctrl)
        cand, pending = tree.expansions.read(keys)  # each new expansion once
        parts.append((tree, ctrl, keys, cand, pending))
        todo.append((tree.states[near[pending.rows]], np.full(len(pending.rows), direction),
                     ctrl[pending.rows, pending.cols]))
    states = np.concatenate([t[0] for t in todo])
    out = np.empty((0, system.dim))
    if len(states):
        out = system.propagate(states, np.concatenate([t[1] for t in todo]),
                               np.concatenate([t[2] for t in todo])[:, None, :])[0][:, 0]
    result, start = [], 0
    for tree, ctrl, keys, cand, pending in parts:
        tree.expansions.keep(pending, out[start : start + len(pending.rows)], cand)
        start += len(pending.rows)
        result.append((cand, ctrl, keys))
    return result


def _trial_rounds(system: ValidityChecker, cand: FloatArray, order: IntArray, usable: BoolArray,
                  vert: IntArray, cid: IntArray, tables: tuple[IntArray, IntArray, int],
                  timings: Timings) -> IntArray:
    """The picks of :func:`choose_candidates` (−1: none), one validity call per round."""
    status, invalid, batch = tables
    n_rows = order.shape[0]
    active, pos, trial_rows, trial_cols, need_check, waiting, picks, retry = \
        _choose.scratch(n_rows)
    n_active = n_rows
    while n_active:
        n_trials, n_wait = _choose.propose(active, n_active, pos, order, usable, vert, cid,
                                           status, invalid, batch, trial_rows, trial_cols,
                                           need_check, waiting)
        if not n_trials:
            break
        rr, jj, t0 = trial_rows[:n_trials], trial_cols[:n_trials], time.perf_counter()
        ok = need_check[:n_trials].copy()  # False: found invalid in an earlier batch
        if np.any(ok):
            ok[ok] = system.is_valid(cand[rr[ok], jj[ok]])
        timings.collision += time.perf_counter() - t0
        n_active = _choose.apply_verdicts(ok, n_trials, trial_rows, trial_cols, waiting,
                                          n_wait, pos, vert, cid, status, invalid, batch,
                                          picks, retry, active)
    return picks


def choose_candidates(
    system: ValidityChecker,
    tree: Tree,
    near: IntArray,
    cand: FloatArray,
    controls: FloatArray,
    d: FloatArray,
    timings: Timings,
    keys: IntArray | None = None,
) -> tuple[IntArray, IntArray]:
    """Alg. 2 l. 4–12: per row the valid candidate closest to its goal.

    Validity (limits, collision) is checked lazily: all rows test their closest candidate in
    one batched call, the rows whose pick was invalid test their next one, and so on. The pick
    is the one a full check of every candidate would give; collision queries drop from 2^n per
    extension to about one. Expansions the vertex already had (same control) are skipped. A
    candidate found invalid in an earlier batch is tried in its turn as any other, but its
    verdict is read back (:class:`ffplan.planning.expansions.Expansions`). The trial rounds'
    bookkeeping is compiled (:mod:`ffplan.planning._choose_kernel`).

    Args:
        system: the validity checker.
        tree: the tree extended (its expansions are read and updated).
        near: the vertex each row extends (rows,).
        cand: candidates (rows, k, dim).
        controls: their controls (rows, k, control_dim).
        d: their distances to the rows' goals (rows, k).
        timings: the collision time is added to it.
        keys: their expansion keys (rows, k) (default: from ``near`` and ``controls``).

    Returns:
        (rows, chosen candidate index per row).
    """
    n_rows = d.shape[0]
    expansions = tree.expansions
    if keys is None:
        keys = expansions.keys(near, controls)
    status, invalid = expansions.tables()
    batch = expansions.begin_batch()
    vert, cid = split(keys)
    vert = np.ascontiguousarray(vert[:, 0]) if n_rows else np.zeros(0, dtype=np.int64)
    order, usable = np.argsort(d, axis=1), np.isfinite(d)
    picks = _trial_rounds(system, cand, order, usable, vert, cid, (status, invalid, batch),
                          timings)
    rows = np.flatnonzero(picks >= 0)
    return rows, picks[rows]


def extend(
    system: PlanningSystem,
    tree: Tree,
    near: IntArray,
    goals: FloatArray,
    cand: FloatArray,
    controls: FloatArray,
    timings: Timings,
    keys: IntArray | None = None,
) -> IntArray:
    """Pick the best valid candidate per row and add it to ``tree``; returns new indices.

    ``keys``: the candidates' expansion keys (default: from ``near`` and ``controls``).
    """
    if cand.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    d = system.distance(cand, goals[:, None, :])
    r, j = choose_candidates(system, tree, near, cand, controls, d, timings, keys)
    if r.size == 0:
        return np.zeros(0, dtype=np.int64)
    t0 = time.perf_counter()
    idx = tree.add(cand[r, j], near[r], controls[r, j])
    timings.nearest += time.perf_counter() - t0
    return idx
