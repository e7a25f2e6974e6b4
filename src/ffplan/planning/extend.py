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
from ffplan.planning.expansions import EXPANDED, UNKNOWN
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
        status = tree.expansions.status(keys)
        unknown = status == UNKNOWN
        rr, jj = np.nonzero(unknown)
        new, first = np.unique(keys[rr, jj], return_index=True)  # once per expansion
        rr, jj = rr[first], jj[first]
        parts.append((tree, ctrl, keys, status, unknown, new))
        todo.append((tree.states[near[rr]], np.full(len(rr), direction), ctrl[rr, jj]))
    states = np.concatenate([t[0] for t in todo])
    out = np.empty((0, system.dim))
    if len(states):
        out = system.propagate(states, np.concatenate([t[1] for t in todo]),
                               np.concatenate([t[2] for t in todo])[:, None, :])[0][:, 0]
    result, start = [], 0
    for tree, ctrl, keys, status, unknown, new in parts:
        cand = tree.expansions.candidates(status)
        if len(new):
            fresh = out[start : start + len(new)]
            cand[unknown] = fresh[np.searchsorted(new, keys[unknown])]
            tree.expansions.store(new, fresh)
            start += len(new)
        result.append((cand, ctrl, keys))
    return result


def _propose(
    active: list[int], order: list[list[int]], pos: list[int], usable: list[list[bool]],
    keys: list[list[int]], skip: tuple[set[int], set[int], set[int]],
) -> tuple[dict[int, int], list[int], list[int], list[int]]:
    """Per active row its next untried candidate: one validity trial each.

    Returns:
        the proposed expansions (key → row), the trial rows and columns, and the rows waiting
        for an earlier row's trial of the same vertex and control.
    """
    k = len(order[0]) if order else 0
    known, taken, invalid = skip
    proposed: dict[int, int] = {}
    trial_rows, trial_cols, waiting = [], [], []
    for r in active:
        order_r, usable_r, keys_r = order[r], usable[r], keys[r]
        while pos[r] < k:
            j = order_r[pos[r]]
            if not usable_r[j]:  # NaN sorts last: not propagated, diverged, or known
                pos[r] = k
                break
            key = keys_r[j]
            if key in known or key in taken or key in invalid:
                pos[r] += 1
                continue
            if key in proposed:  # same vertex and control as an earlier row: wait for it
                waiting.append(r)
                break
            proposed[key] = r
            trial_rows.append(r)
            trial_cols.append(j)
            pos[r] += 1
            break
    return proposed, trial_rows, trial_cols, waiting


def _verdicts(system: ValidityChecker, trials: FloatArray, keys: list[int],
              known_invalid: set[int], timings: Timings) -> BoolArray:
    """Validity of trial candidates (M, dim): False where found invalid before, else checked."""
    t0 = time.perf_counter()
    ok = np.array([key not in known_invalid for key in keys], dtype=bool)
    if np.any(ok):  # the verdicts not known yet
        ok[ok] = system.is_valid(trials[ok])
    timings.collision += time.perf_counter() - t0
    return ok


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
    verdict is read back instead of computed (:class:`ffplan.planning.expansions.Expansions`).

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
    n_rows, k = d.shape
    known_keys = tree.expansions
    if keys is None:
        keys = known_keys.keys(near, controls)
    known = set(keys[known_keys.status(keys) == EXPANDED].tolist())
    order = np.argsort(d, axis=1).tolist()
    usable = np.isfinite(d).tolist()
    key_rows = keys.tolist()
    pos, active = [0] * n_rows, list(range(n_rows))  # pos: next position in ``order``
    picks = np.full(n_rows, -1, dtype=np.int64)
    taken: set[int] = set()  # picked in this batch (earlier rows first)
    invalid: set[int] = set()
    while active:
        proposed, trial_rows, trial_cols, waiting = _propose(
            active, order, pos, usable, key_rows, (known, taken, invalid))
        if not trial_rows:
            break
        rr, jj = np.asarray(trial_rows), np.asarray(trial_cols)
        ok = _verdicts(system, cand[rr, jj], list(proposed), known_keys.invalid, timings)
        for key, good in zip(proposed, ok.tolist(), strict=True):
            (taken if good else invalid).add(key)
        picks[rr[ok]] = jj[ok]
        retry = set(rr[~ok].tolist()) | set(waiting)
        active = [r for r in sorted(retry) if pos[r] < k or r in waiting]
    rows = np.flatnonzero(picks >= 0)
    known_keys.mark_expanded(list(taken))
    known_keys.mark_invalid(list(invalid))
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
