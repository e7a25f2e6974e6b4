"""Exact nearest neighbours under a sum-of-norms metric, for trees that grow.

Eq. 21 is a weighted sum of norms, not a Euclidean distance, so a KD-tree cannot answer it
directly. The system supplies an embedding e(·) with ‖e(a) − e(b)‖ ≤ d(a, b). A query takes the
k Euclidean-nearest stored points, computes d for them, and is exact as soon as the k-th
Euclidean distance reaches the best d found (no unseen point can beat it: its d is at least its
Euclidean distance); otherwise a ball query of radius best-d collects every possible winner.
Points added since the last KD-tree build sit in a small buffer that is scanned exactly; the
tree is rebuilt when the buffer outgrows a fraction of it, so the total build cost stays
O(N log² N) and a query O(log N + buffer).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree

from ffplan._types import FloatArray, IntArray

Metric = Callable[[FloatArray, FloatArray], FloatArray]


class NearestNeighbors:
    """Growing set of states with exact nearest-neighbour queries.

    Args:
        dim: state dimension.
        metric: exact distance (broadcasting).
        embed: Euclidean lower-bound embedding.
        k: Euclidean candidates per query before the exactness check.
        rebuild_fraction: rebuild the KD-tree when the buffer exceeds this share of it.
    """

    def __init__(
        self,
        dim: int,
        metric: Metric,
        embed: Callable[[FloatArray], FloatArray],
        k: int = 16,
        rebuild_fraction: float = 0.05,
        min_buffer: int = 384,
    ) -> None:
        self.dim = dim
        self.metric = metric
        self.embed_fn = embed
        self.k = k
        self.rebuild_fraction = rebuild_fraction
        self.min_buffer = min_buffer
        self.states = np.empty((1024, dim))
        self.emb: FloatArray | None = None
        self.size = 0
        self._tree: cKDTree | None = None
        self._tree_size = 0

    def add(self, states: FloatArray) -> IntArray:
        """Store states (M, dim); returns their indices."""
        states = np.atleast_2d(states)
        m = states.shape[0]
        emb = self.embed_fn(states)
        if self.emb is None:
            self.emb = np.empty((self.states.shape[0], emb.shape[1]))
        while self.size + m > self.states.shape[0]:
            grow = self.states.shape[0]
            self.states = np.concatenate([self.states, np.empty((grow, self.dim))])
            self.emb = np.concatenate([self.emb, np.empty((grow, self.emb.shape[1]))])
        idx = np.arange(self.size, self.size + m)
        self.states[idx] = states
        self.emb[idx] = emb
        self.size += m
        buffered = self.size - self._tree_size
        if buffered > max(self.min_buffer, self.rebuild_fraction * self._tree_size):
            self._tree = cKDTree(self.emb[: self.size])
            self._tree_size = self.size
        return idx

    def nearest(self, queries: FloatArray) -> tuple[IntArray, FloatArray]:
        """Index and distance of the exact nearest stored state for each query (Q, dim)."""
        queries = np.atleast_2d(queries)
        nq = queries.shape[0]
        best_d = np.full(nq, np.inf)
        best_i = np.zeros(nq, dtype=np.int64)
        if self.size == 0:
            raise ValueError("nearest() on an empty set")
        q_emb = self.embed_fn(queries)
        kth = np.zeros(nq)
        if self._tree is not None:
            k = min(self.k, self._tree_size)
            e_dist, e_idx = self._tree.query(q_emb, k=k)
            e_dist = e_dist.reshape(nq, k)
            e_idx = e_idx.reshape(nq, k)
            d = self.metric(self.states[e_idx], queries[:, None, :])
            j = np.argmin(d, axis=1)
            best_d = d[np.arange(nq), j]
            best_i = e_idx[np.arange(nq), j]
            kth = e_dist[:, -1] if k < self._tree_size else np.full(nq, np.inf)
        if self.size > self._tree_size:
            buf = np.arange(self._tree_size, self.size)
            d = self.metric(self.states[None, buf, :], queries[:, None, :])
            j = np.argmin(d, axis=1)
            better = d[np.arange(nq), j] < best_d
            best_d = np.where(better, d[np.arange(nq), j], best_d)
            best_i = np.where(better, buf[j], best_i)
        if self._tree is not None and len(todo := np.flatnonzero(kth < best_d)):
            # the k-th Euclidean candidate is still closer than the best exact distance: any
            # point within the Euclidean ball of that radius may win, so check all of them
            balls = self._tree.query_ball_point(q_emb[todo], best_d[todo], return_sorted=False)
            counts = np.fromiter((len(b) for b in balls), dtype=np.int64, count=len(balls))
            if counts.sum():
                flat = np.concatenate([np.asarray(b, dtype=np.int64) for b in balls])
                owner = np.repeat(np.arange(len(todo)), counts)  # sorted: grouped by query
                d = self.metric(self.states[flat], queries[todo][owner])
                starts = np.concatenate([[0], np.cumsum(counts)[:-1]])[counts > 0]
                rows = owner[starts]
                # per-query minimum without sorting: segment minima, then the first position
                # in each segment that attains it
                mins = np.minimum.reduceat(d, starts)
                hit = np.flatnonzero(d == np.repeat(mins, counts[counts > 0]))
                first = np.searchsorted(hit, starts)
                winner = hit[first]
                better = mins < best_d[todo][rows]
                r_idx = todo[rows][better]
                best_d[r_idx] = mins[better]
                best_i[r_idx] = flat[winner][better]
        return best_i, best_d
