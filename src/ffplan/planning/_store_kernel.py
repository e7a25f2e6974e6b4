"""Compiled look-up and storage of propagated candidates (:mod:`ffplan.planning.expansions`).

A batch of extensions reads, per (row, control), the candidate its vertex already has, or
marks the expansion for propagation (once, however many rows share it); after the batched
propagation the new candidates are stored and handed to the rows. Loops over a few hundred
entries with table look-ups: compiled, one call each instead of a dozen NumPy calls.
"""

from __future__ import annotations

import numpy as np

from ffplan._jit import cached_njit

UNKNOWN, EXPANDED = -1, -2  # as ffplan.planning.expansions
PENDING = -3  # status PENDING − i: propagated as the i-th new expansion of this batch


@cached_njit(boundscheck=False)
def read(table, store, vert, cid, cand, slot, todo_r, todo_j):
    """Candidates of rows (vertex, control ids) from the store; the rest to propagate.

    Args:
        table: the status table [vertex, control id] (pending entries marked in place).
        store: the stored candidates (rows, dim).
        vert: each row's vertex (rows,).
        cid: each row's control ids (rows, k).
        cand: written (rows, k, dim): stored candidates, NaN where expanded (the others are
            written by :func:`keep`).
        slot: written (rows, k): the index of the new expansion an entry waits for, or −1.
        todo_r: written: the row of each new expansion.
        todo_j: written: its column.

    Returns:
        the number of new expansions (each vertex and control once).
    """
    n = 0
    for r in range(cid.shape[0]):
        v = vert[r]
        for j in range(cid.shape[1]):
            c = cid[r, j]
            st = table[v, c]
            slot[r, j] = -1
            if st >= 0:
                cand[r, j, :] = store[st]
            elif st == UNKNOWN:
                table[v, c] = PENDING - n
                todo_r[n], todo_j[n] = r, j
                slot[r, j] = n
                n += 1
            elif st <= PENDING:  # a row before this one waits for the same expansion
                slot[r, j] = PENDING - st
            else:
                cand[r, j, :] = np.nan
    return n


@cached_njit(boundscheck=False)
def keep(table, store, stored, max_rows, vert, cid, todo_r, todo_j, fresh, cand, slot):
    """Store the new candidates ``fresh`` (n, dim) while there is room; fill the rows' entries.

    ``store`` must hold min(stored + n, max_rows) rows; an expansion not stored is UNKNOWN
    again (propagated again when needed: the same bits). Returns the new count of stored rows.
    """
    for i in range(fresh.shape[0]):
        v, c = vert[todo_r[i]], cid[todo_r[i], todo_j[i]]
        if stored < max_rows:
            store[stored, :] = fresh[i]
            table[v, c] = stored
            stored += 1
        else:
            table[v, c] = UNKNOWN
    for r in range(slot.shape[0]):
        for j in range(slot.shape[1]):
            if slot[r, j] >= 0:
                cand[r, j, :] = fresh[slot[r, j]]
    return stored
