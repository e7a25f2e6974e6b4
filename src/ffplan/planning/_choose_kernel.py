"""Compiled steps of the lazy candidate choice (:func:`ffplan.planning.extend.choose_candidates`).

A batch of extensions picks, per row, its valid candidate closest to the goal, testing the
rows' next candidates in trial rounds (one validity call per round). What a round proposes and
what its verdicts do to the rows are loops over a few dozen rows with table look-ups: here
they run compiled, between the validity calls, which stay in Python (the system's collision
check).

The tables are :class:`ffplan.planning.expansions.Expansions`'s, indexed [vertex, control id]:
``status`` (EXPANDED: the vertex has that child, or took it in this batch) and ``invalid``
(0: never found invalid, else the number of the batch that found it invalid).
"""

from __future__ import annotations

import numpy as np

from ffplan._jit import cached_njit

EXPANDED = -2  # as ffplan.planning.expansions.EXPANDED


@cached_njit(boundscheck=False)
def propose(active, n_active, pos, order, usable, vert, cid, status, invalid, batch,
            trial_rows, trial_cols, need_check, waiting):
    """Per active row its next untried candidate: one validity trial each.

    A row skips candidates its vertex was expanded with (before or in this batch) and those
    found invalid in this batch; it stops at the first unusable one (NaN distances sort
    last); it waits when an earlier row of this round tries the same vertex and control.

    Args:
        active: rows to advance, ascending (their first ``n_active`` entries).
        n_active: how many.
        pos: per row its next position in ``order`` (advanced in place).
        order: per row its candidates by distance to the goal (rows, k).
        usable: whether each candidate's distance is finite (rows, k).
        vert: the vertex of each row (rows,).
        cid: the control id of each candidate (rows, k).
        status: the status table (vertices, control ids).
        invalid: the invalid table (vertices, control ids).
        batch: the number of this batch (see the module docstring).
        trial_rows: written, the row of each trial (one per row at most).
        trial_cols: written, its candidate.
        need_check: written per trial: False when its candidate was found invalid before.
        waiting: written, the rows that wait.

    Returns:
        (trials, waiting rows).
    """
    k = order.shape[1]
    n_trials, n_wait = 0, 0
    for a in range(n_active):
        r = active[a]
        v = vert[r]
        while pos[r] < k:
            j = order[r, pos[r]]
            if not usable[r, j]:
                pos[r] = k
                break
            c = cid[r, j]
            if status[v, c] == EXPANDED or invalid[v, c] == batch:
                pos[r] += 1
                continue
            clash = False
            for t in range(n_trials):
                if vert[trial_rows[t]] == v and cid[trial_rows[t], trial_cols[t]] == c:
                    clash = True
                    break
            if clash:  # same vertex and control as an earlier row's trial: wait for it
                waiting[n_wait] = r
                n_wait += 1
                break
            trial_rows[n_trials] = r
            trial_cols[n_trials] = j
            need_check[n_trials] = invalid[v, c] == 0
            n_trials += 1
            pos[r] += 1
            break
    return n_trials, n_wait


@cached_njit(boundscheck=False)
def apply_verdicts(ok, n_trials, trial_rows, trial_cols, waiting, n_wait, pos, vert, cid,
                   status, invalid, batch, picks, retry, active):
    """Record a round's verdicts; the rows to advance next are written into ``active``.

    A valid trial is the row's pick (its vertex and control marked EXPANDED); an invalid one
    is marked invalid in this batch, and its row tries again, as do the waiting rows.

    Returns:
        how many rows are active next.
    """
    k = 0
    for t in range(n_trials):
        r, j = trial_rows[t], trial_cols[t]
        v, c = vert[r], cid[r, j]
        if ok[t]:
            status[v, c] = EXPANDED
            picks[r] = j
        else:
            invalid[v, c] = batch
            retry[r] = True
    for w in range(n_wait):
        retry[waiting[w]] = True
    n_cols = cid.shape[1]
    for r in range(retry.shape[0]):
        if retry[r]:
            retry[r] = False
            if pos[r] < n_cols or _contains(waiting, n_wait, r):
                active[k] = r
                k += 1
    return k


@cached_njit(boundscheck=False, inline="always")
def _contains(values, n, x):
    for i in range(n):
        if values[i] == x:
            return True
    return False


def scratch(n_rows: int) -> tuple[np.ndarray, ...]:
    """The per-batch arrays of :func:`propose` and :func:`apply_verdicts`."""
    return (np.arange(n_rows, dtype=np.int64), np.zeros(n_rows, dtype=np.int64),
            np.empty(n_rows, dtype=np.int64), np.empty(n_rows, dtype=np.int64),
            np.empty(n_rows, dtype=np.bool_), np.empty(n_rows, dtype=np.int64),
            np.full(n_rows, -1, dtype=np.int64), np.zeros(n_rows, dtype=np.bool_))
