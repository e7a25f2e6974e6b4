"""What a tree knows of its vertices' expansions (Alg. 2): candidates, children, failures.

An extension propagates every candidate control from its vertex. A vertex is picked again and
again (on the paper scenario at 50,000 vertices per tree, 53 % of the extensions start from a
vertex extended before), and a candidate is a function of its vertex, control and time
direction alone (the propagators integrate each row on its own), so it is propagated once and
kept: a later extension of the vertex reads it back, bit for bit what propagating it again
would give. Likewise a candidate found invalid stays invalid (the validity check is a function
of the state): its verdict is kept and not computed again. A control the vertex was expanded
with is not tried again (no duplicate children).

An expansion is keyed by one integer: the vertex in the high bits, the control's id (a small
integer per distinct control, by its bytes) in the low 32.
"""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray, IntArray

#: status of a key: never propagated, or expanded (the vertex has that child); a status ≥ 0 is
#: the row of the propagated candidate in the store
UNKNOWN, EXPANDED = -1, -2
_CONTROL_BITS = 32


class Expansions:
    """The expansions of one tree's vertices.

    Args:
        dim: state dimension (of the stored candidates).
    """

    def __init__(self, dim: int) -> None:
        self._control_ids: dict[bytes, int] = {}
        self._status: dict[int, int] = {}
        self._invalid: set[int] = set()
        self._store = np.empty((1024, dim))
        self._stored = 0

    def keys(self, vertices: IntArray, controls: FloatArray) -> IntArray:
        """Keys (B, k) of the expansions of vertices (B,) under controls (B, k, control_dim)."""
        B, k, width = controls.shape
        flat = np.ascontiguousarray(controls, dtype=np.float64).reshape(B * k, width)
        rows = flat.view(np.dtype((np.void, 8 * width))).ravel()
        distinct, inverse = np.unique(rows, return_inverse=True)
        ids = np.array([self._control_id(c.tobytes()) for c in distinct], dtype=np.int64)
        control = ids[inverse.reshape(-1)].reshape(B, k)
        return (np.asarray(vertices, dtype=np.int64)[:, None] << _CONTROL_BITS) | control

    def key(self, vertex: int, control: FloatArray) -> int:
        """The key of one expansion."""
        return self.keys(np.array([vertex]), np.asarray(control)[None, None, :]).item()

    def _control_id(self, control: bytes) -> int:
        cid = self._control_ids.setdefault(control, len(self._control_ids))
        if cid >= 1 << _CONTROL_BITS:
            raise ValueError(f"more than 2^{_CONTROL_BITS} distinct controls in one tree")
        return cid

    def status(self, keys: IntArray) -> IntArray:
        """Per key: UNKNOWN, EXPANDED, or the row of its stored candidate."""
        get = self._status.get
        flat = [get(key, UNKNOWN) for key in keys.ravel().tolist()]
        return np.array(flat, dtype=np.int64).reshape(keys.shape)

    def store(self, keys: IntArray, candidates: FloatArray) -> IntArray:
        """Keep propagated candidates (M, dim) of distinct unknown keys (M,); their rows."""
        m = len(keys)
        while self._stored + m > self._store.shape[0]:
            self._store = np.concatenate([self._store, np.empty_like(self._store)])
        rows = np.arange(self._stored, self._stored + m)
        self._store[rows] = candidates
        self._stored += m
        self._status.update(zip(keys.tolist(), rows.tolist(), strict=True))
        return rows

    def candidates(self, status: IntArray) -> FloatArray:
        """Stored candidates of statuses (…,), NaN rows where none is stored."""
        out = self._store[np.maximum(status, 0)]
        out[status < 0] = np.nan
        return out

    def mark_expanded(self, keys: list[int]) -> None:
        """Record expansions made (their candidates are not needed again)."""
        self._status.update(dict.fromkeys(keys, EXPANDED))

    def mark_invalid(self, keys: list[int]) -> None:
        """Record candidates found invalid."""
        self._invalid.update(keys)

    def is_expanded(self, key: int) -> bool:
        """Whether the vertex of ``key`` was expanded with its control."""
        return self._status.get(key) == EXPANDED

    @property
    def invalid(self) -> set[int]:
        """Keys of the candidates found invalid (read-only use)."""
        return self._invalid
