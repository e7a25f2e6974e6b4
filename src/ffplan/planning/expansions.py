"""What a tree knows of its vertices' expansions (Alg. 2): candidates, children, failures.

An extension propagates every candidate control from its vertex. A vertex is picked again and
again (on the paper scenario, keeping the candidates cuts the forward-dynamics evaluations of a
50,000-vertex run by a third: ``benchmarks/plan_paper.py``'s ``aba_evaluations``), and a
candidate is a function of its vertex, control and time
direction alone (the propagators integrate each row on its own), so it is propagated once and
kept: a later extension of the vertex reads it back, bit for bit what propagating it again
would give. Likewise a candidate found invalid stays invalid (the validity check is a function
of the state): its verdict is kept and not computed again. A control the vertex was expanded
with is not tried again (no duplicate children).

An expansion is keyed by one integer: the vertex in the high bits, the control's id (a small
integer per distinct control, by its bytes) in the low 32.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.planning import _store_kernel as _store

#: status of a key: never propagated, or expanded (the vertex has that child); a status ≥ 0 is
#: the row of the propagated candidate in the store
UNKNOWN, EXPANDED = -1, -2
#: memory for the stored candidates of one tree (bytes)
MAX_STORE_BYTES = 128 * 2**20
_CONTROL_BITS = 32
_CONTROL_MASK = (1 << _CONTROL_BITS) - 1


@dataclass(frozen=True)
class Pending:
    """The new expansions of an :meth:`Expansions.read`, to propagate.

    ``rows``, ``cols``: the first entry of each; ``slot``: per entry its index among them
    (−1: none); ``vert``, ``cid``: the rows' vertices and control ids.
    """

    vert: IntArray
    cid: IntArray
    slot: IntArray
    rows: IntArray
    cols: IntArray


class Expansions:
    """The expansions of one tree's vertices.

    Statuses sit in a table of vertices × distinct controls (int32): meant for finite control
    sets such as the 2^n bang-bang sign vectors (a 50,000-vertex tree of the Panda's 128 uses
    25 MB).

    Args:
        dim: state dimension (of the stored candidates).
        max_bytes: memory for stored candidates (the paper's 50,000-vertex trees propagate
            ~150,000 each, 10 MB; a UR5 tree under all 64 controls ~39 per vertex in
            ``benchmarks/plan_3d.py``: ~340 MB at 50,000 vertices; 0: none stored).
    """

    def __init__(self, dim: int, max_bytes: int = MAX_STORE_BYTES) -> None:
        self._max_rows = max(0, max_bytes // (8 * dim))
        self._control_ids: dict[bytes, int] = {}
        # the ids of the last broadcast block of controls (the same block every batch)
        self._last_block: tuple[bytes, IntArray, int] = (b"", np.empty(0, dtype=np.int64), -1)
        self._table = np.full((1024, 4), UNKNOWN, dtype=np.int32)
        # per key: 0, or the number of the batch whose validity check found it invalid
        self._invalid = np.zeros((1024, 4), dtype=np.int32)
        self._batch = 0
        self._store = np.empty((min(1024, self._max_rows), dim))
        self._stored = 0

    def keys(self, vertices: IntArray, controls: FloatArray) -> IntArray:
        """Keys (B, k) of the expansions of vertices (B,) under controls (B, k, control_dim)."""
        B, k, width = controls.shape
        if B and controls.strides[0] == 0:  # every row the same controls (broadcast)
            block = np.ascontiguousarray(controls[0]).tobytes()
            if self._last_block[0] != block:
                ids = self._ids(controls[0])
                self._last_block = (block, ids, int(ids.max(initial=-1)))
            control = np.broadcast_to(self._last_block[1][None, :], (B, k))
            top = self._last_block[2]
        else:
            control = self._ids(controls.reshape(B * k, width)).reshape(B, k)
            top = int(control.max(initial=-1))
        vertices = np.asarray(vertices, dtype=np.int64)
        self._reserve(int(vertices.max(initial=-1)) + 1, top + 1)
        return (vertices[:, None] << _CONTROL_BITS) | control

    def _ids(self, controls: FloatArray) -> IntArray:
        """The id of each control (M, control_dim), by its bytes."""
        flat = np.ascontiguousarray(controls, dtype=np.float64)
        rows = flat.view(np.dtype((np.void, 8 * flat.shape[1]))).ravel()
        distinct, inverse = np.unique(rows, return_inverse=True)
        ids = np.array([self._control_id(c.tobytes()) for c in distinct], dtype=np.int64)
        return ids[inverse.reshape(-1)]

    def key(self, vertex: int, control: FloatArray) -> int:
        """The key of one expansion."""
        return self.keys(np.array([vertex]), np.asarray(control)[None, None, :]).item()

    def _control_id(self, control: bytes) -> int:
        cid = self._control_ids.setdefault(control, len(self._control_ids))
        if cid > _CONTROL_MASK:
            raise ValueError(f"more than 2^{_CONTROL_BITS} distinct controls in one tree")
        return cid

    def _reserve(self, vertices: int, controls: int) -> None:
        """Grow the table to at least this many vertices and control ids."""
        rows, cols = self._table.shape
        if vertices <= rows and controls <= cols:
            return
        while rows < vertices:
            rows *= 2
        while cols < controls:
            cols *= 2
        table = np.full((rows, cols), UNKNOWN, dtype=np.int32)
        table[: self._table.shape[0], : self._table.shape[1]] = self._table
        self._table = table
        invalid = np.zeros((rows, cols), dtype=np.int32)
        invalid[: self._invalid.shape[0], : self._invalid.shape[1]] = self._invalid
        self._invalid = invalid

    def status(self, keys: IntArray) -> IntArray:
        """Per key: UNKNOWN, EXPANDED, or the row of its stored candidate."""
        return self._table[keys >> _CONTROL_BITS, keys & _CONTROL_MASK].astype(np.int64)

    def store(self, keys: IntArray, candidates: FloatArray) -> None:
        """Keep propagated candidates (M, dim) of distinct unknown keys (M,).

        At most ``max_bytes`` of candidates are kept; once full, later ones are not (they are
        propagated again when needed: the same bits either way).
        """
        m = min(len(keys), self._max_rows - self._stored)
        if m <= 0:
            return
        while self._stored + m > self._store.shape[0]:
            grown = min(2 * self._store.shape[0], self._max_rows)
            self._store = np.concatenate([self._store,
                                          np.empty((grown - self._store.shape[0],
                                                    self._store.shape[1]))])
        rows = np.arange(self._stored, self._stored + m)
        self._store[rows] = candidates[:m]
        self._stored += m
        self._table[keys[:m] >> _CONTROL_BITS, keys[:m] & _CONTROL_MASK] = rows

    def read(self, keys: IntArray) -> tuple[FloatArray, Pending]:
        """Candidates (B, k, dim) of keys (B, k) and what must be propagated (compiled).

        Stored candidates are read back, NaN where expanded; the rest waits for
        :meth:`keep`, each new expansion once.
        """
        vert, cid = split(keys)
        vert = np.ascontiguousarray(vert[:, 0]) if len(keys) else np.zeros(0, dtype=np.int64)
        cand = np.empty(keys.shape + (self._store.shape[1],))
        slot = np.empty(keys.shape, dtype=np.int64)
        todo_r, todo_j = np.empty(keys.size, dtype=np.int64), np.empty(keys.size, dtype=np.int64)
        n = _store.read(self._table, self._store, vert, cid, cand, slot, todo_r, todo_j)
        return cand, Pending(vert, cid, slot, todo_r[:n], todo_j[:n])

    def keep(self, pending: Pending, fresh: FloatArray, cand: FloatArray) -> None:
        """Store the propagated candidates of :meth:`read` (as room allows); fill ``cand``."""
        need = min(self._stored + len(fresh), self._max_rows)
        while need > self._store.shape[0]:
            grown = min(2 * self._store.shape[0], self._max_rows)
            self._store = np.concatenate([self._store,
                                          np.empty((grown - self._store.shape[0],
                                                    self._store.shape[1]))])
        self._stored = _store.keep(self._table, self._store, self._stored, self._max_rows,
                                   pending.vert, pending.cid, pending.rows, pending.cols,
                                   np.ascontiguousarray(fresh, dtype=float), cand, pending.slot)

    def candidates(self, status: IntArray) -> FloatArray:
        """Stored candidates of statuses (…,), NaN rows where none is stored."""
        out = self._store[np.maximum(status, 0)]
        out[status < 0] = np.nan
        return out

    def mark_expanded(self, keys: list[int]) -> None:
        """Record expansions made (their candidates are not needed again)."""
        k = np.asarray(keys, dtype=np.int64)
        self._table[k >> _CONTROL_BITS, k & _CONTROL_MASK] = EXPANDED

    def mark_invalid(self, keys: list[int]) -> None:
        """Record candidates found invalid (in a batch of their own)."""
        k = np.asarray(keys, dtype=np.int64)
        self._invalid[k >> _CONTROL_BITS, k & _CONTROL_MASK] = self.begin_batch()

    def is_invalid(self, key: int) -> bool:
        """Whether the candidate of ``key`` was found invalid."""
        return bool(self._invalid[key >> _CONTROL_BITS, key & _CONTROL_MASK] != 0)

    def begin_batch(self) -> int:
        """The number of a new batch of choices (the invalid table's stamps, from 1)."""
        self._batch += 1
        return self._batch

    def tables(self) -> tuple[np.ndarray, np.ndarray]:
        """The status and invalid tables [vertex, control id], for compiled choices.

        Status: as :meth:`status`; invalid: 0, or the number of the batch that found the
        candidate invalid (:func:`ffplan.planning._choose_kernel.propose`). Keys of both
        are split by :func:`split`. Valid until the next :meth:`keys` grows them.
        """
        return self._table, self._invalid

    def is_expanded(self, key: int) -> bool:
        """Whether the vertex of ``key`` was expanded with its control."""
        return bool(self.status(np.array([key], dtype=np.int64))[0] == EXPANDED)


def split(keys: IntArray) -> tuple[IntArray, IntArray]:
    """(vertex, control id) of keys."""
    return keys >> _CONTROL_BITS, keys & _CONTROL_MASK
