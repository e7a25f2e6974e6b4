"""EXTEND_TREE (Algorithm 2), batched: what the bi-directional and the one-tree RRT share.

An extension of a vertex towards a goal propagates every candidate control, drops candidates
that violate the constraints, and keeps the one closest to the goal. Many extensions are
propagated in one batched call (:func:`propagate_unexpanded`); validity is checked lazily
(:func:`choose_candidates`); the picks are added to the tree (:func:`extend`).
"""

from __future__ import annotations

import time

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.planning.planner import Timings
from ffplan.planning.roles import PlanningSystem, ValidityChecker
from ffplan.planning.tree import Tree

_Key = tuple[int, bytes]  # (vertex, control bytes): one expansion


def propagate_unexpanded(
    system: PlanningSystem, segments: list[tuple[Tree, IntArray, float]],
    rng: np.random.Generator,
) -> list[tuple[FloatArray, FloatArray]]:
    """Candidates of every (tree, nearest vertices, time direction) segment in one call.

    The controls are drawn once for all rows (from ``rng``, the planner's generator, when the
    control set draws a random subset). A vertex is never expanded twice with the same
    control, so only the controls a vertex has not been expanded with are propagated; the
    others come back as NaN rows (about a fifth of the candidates of a 10,000-vertex paper
    run).

    Returns:
        per segment, candidates (rows, k, dim) and their controls (rows, k, control_dim).
    """
    counts = [len(near) for _, near, _ in segments]
    total = sum(counts)
    controls = np.asarray(system.draw_controls(rng, total))
    k = controls.shape[1]
    fresh = np.ones((total, k), dtype=bool)
    row = 0
    for tree, near, _ in segments:
        if tree.expanded:
            for r, v in enumerate(near.tolist()):
                for j in range(k):
                    if (v, controls[row + r, j].tobytes()) in tree.expanded:
                        fresh[row + r, j] = False
        row += len(near)
    states = np.concatenate([tree.states[near] for tree, near, _ in segments])
    direction = np.concatenate([np.full(len(near), d) for _, near, d in segments])
    rr, jj = np.nonzero(fresh)
    cand = np.full((total, k, system.dim), np.nan)
    if rr.size:
        out, _ = system.propagate(states[rr], direction[rr], controls[rr, jj][:, None, :])
        cand[rr, jj] = out[:, 0]
    result, row = [], 0
    for c in counts:
        result.append((cand[row : row + c], controls[row : row + c]))
        row += c
    return result


def _propose(
    active: list[int], order: IntArray, pos: IntArray, d: FloatArray, near: IntArray,
    controls: FloatArray, skip: tuple[set[_Key], ...],
) -> tuple[dict[_Key, int], list[int], list[int], list[int]]:
    """Per active row its next untried candidate: one validity trial each.

    Returns:
        the proposed expansions (key → row), the trial rows and columns, and the rows waiting
        for an earlier row's trial of the same vertex and control.
    """
    k = d.shape[1]
    expanded, taken, invalid = skip
    proposed: dict[_Key, int] = {}
    trial_rows, trial_cols, waiting = [], [], []
    for r in active:
        while pos[r] < k:
            j = int(order[r, pos[r]])
            if not np.isfinite(d[r, j]):  # not propagated (expanded before) or diverged
                pos[r] = k
                break
            key = (int(near[r]), controls[r, j].tobytes())
            if key in expanded or key in taken or key in invalid:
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


def choose_candidates(
    system: ValidityChecker,
    tree: Tree,
    near: IntArray,
    cand: FloatArray,
    controls: FloatArray,
    d: FloatArray,
    timings: Timings,
) -> tuple[IntArray, IntArray]:
    """Alg. 2 l. 4–12: per row the valid candidate closest to its goal.

    Validity (limits, collision) is checked lazily: all rows test their closest candidate in
    one batched call, the rows whose pick was invalid test their next one, and so on. The pick
    is the one a full check of every candidate would give; collision queries drop from 2^n per
    extension to about one. Expansions the vertex already had (same control) are skipped.

    Returns:
        (rows, chosen candidate index per row).
    """
    n_rows, k = d.shape
    order = np.argsort(d, axis=1)
    pos = np.zeros(n_rows, dtype=np.int64)  # next position in ``order`` per row
    picks = np.full(n_rows, -1, dtype=np.int64)
    taken: set[_Key] = set()  # picked in this batch (earlier rows first)
    invalid: set[_Key] = set()
    active = list(range(n_rows))
    dim = cand.shape[-1]
    while active:
        proposed, trial_rows, trial_cols, waiting = _propose(
            active, order, pos, d, near, controls, (tree.expanded, taken, invalid))
        if not trial_rows:
            break
        rr, jj = np.asarray(trial_rows), np.asarray(trial_cols)
        t0 = time.perf_counter()
        ok = system.is_valid(cand[rr, jj].reshape(-1, dim))
        timings.collision += time.perf_counter() - t0
        for key, good in zip(proposed, ok.tolist(), strict=True):
            (taken if good else invalid).add(key)
        picks[rr[ok]] = jj[ok]
        retry = set(rr[~ok].tolist()) | set(waiting)
        active = [r for r in sorted(retry) if pos[r] < k or r in waiting]
    rows = np.flatnonzero(picks >= 0)
    tree.expanded |= taken
    return rows, picks[rows]


def extend(
    system: PlanningSystem,
    tree: Tree,
    near: IntArray,
    goals: FloatArray,
    cand: FloatArray,
    controls: FloatArray,
    timings: Timings,
) -> IntArray:
    """Pick the best valid candidate per row and add it to ``tree``; returns new indices."""
    if cand.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    d = system.distance(cand, goals[:, None, :])
    r, j = choose_candidates(system, tree, near, cand, controls, d, timings)
    if r.size == 0:
        return np.zeros(0, dtype=np.int64)
    t0 = time.perf_counter()
    idx = tree.add(cand[r, j], near[r], controls[r, j])
    timings.nearest += time.perf_counter() - t0
    return idx
