"""Exact nearest neighbours under a sum-of-norms metric, for trees that grow.

Eq. 21 is a weighted sum of norms, not a Euclidean distance, so a KD-tree cannot answer it
directly, and a Euclidean ball around a far query holds many points that cannot win (on the
paper scenario at 50,000 vertices, a random goal's ball of the true nearest distance holds
~1,150 vertices; this structure checks ~265: ``python benchmarks/nn_checks.py``). It prunes
with the metric's own bound instead.

The system supplies an embedding e(·) split into consecutive groups, one per term of the metric,
with ‖e_g(a) − e_g(b)‖ ≤ term_g(a, b), so d(a, b) ≥ Σ_g ‖e_g(a) − e_g(b)‖. Stored points sit in
balanced KD-trees (median splits on the widest coordinate, leaves of at most ``leaf_size``
points) whose every node keeps its bounding box in embedding space. For a box B,
Σ_g dist(e_g(q), B_g) bounds d(q, p) from below for every point p under the node — the exact
product-box bound of the sum of norms, tighter than any single Euclidean ball. A query
(vectorised over a batch and over all trees, level by level):

1. descends greedily to the leaf with the smaller bound at each node and scans it exactly: an
   upper bound u;
2. descends again keeping every node whose bound is below u, then scans the surviving leaves
   in rounds of increasing bound (the best-bounded few of each query first, which tighten u,
   then those that can still beat it). The minimum found is the nearest: a pruned node cannot
   hold a point closer than the best distance found.

That is the NumPy path, for any metric given as a callable. When the system also says how
each group's term follows from the embedding (``kinds``), queries run compiled instead
(:mod:`ffplan.planning._nn_kernel`): the same trees and bound, walked depth first per query,
with eq. 21 evaluated on the embeddings.

Growth: new points wait in a small buffer that is scanned exactly; when it fills it becomes a
new KD-tree, and trees of similar size are merged and rebuilt (the logarithmic method: each
point is rebuilt O(log N) times, so building costs O(N log² N) overall).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numba
import numpy as np

from ffplan._threads import plan_threads
from ffplan._types import FloatArray, IntArray
from ffplan.planning import _nn_kernel as _kernel
from ffplan.planning.kdtree import KDTree, build_kdtree, concat_ranges

Metric = Callable[[FloatArray, FloatArray], FloatArray]
_NO_INDEX = np.iinfo(np.int64).max
_MAX_THREADS = int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
#: queries per parallel chunk of a compiled search: a fixed size, not a share of the threads
_CHUNK = 16


@dataclass(frozen=True)
class NearestOptions:
    """How a :class:`NearestNeighbors` stores its points and scans its leaves.

    The answers do not depend on these, only the work done to find them.

    Attributes:
        leaf_size: at most this many points per leaf.
        buffer_size: points kept unsorted (scanned exactly) before they become a KD-tree.
        rounds: leaves are scanned in rounds of increasing bound rank, pruned again before each
            round: ranks below rounds[0], then below rounds[1], ..., then the rest.
    """

    leaf_size: int = 16
    buffer_size: int = 128
    rounds: tuple[int, ...] = (2, 8, 32)


class NearestNeighbors:
    """Growing set of states with exact nearest-neighbour queries.

    Args:
        dim: state dimension.
        metric: exact distance (broadcasting).
        embed: lower-bound embedding, see the module docstring.
        groups: sizes of the embedding's consecutive groups (their norms are summed in the
            bound); ``None``: one group, i.e. the plain Euclidean bound ‖e(a) − e(b)‖ ≤ d.
        kinds: per group, how its term of the metric follows from the embedding ("euclidean",
            "circle", "rotation": see :mod:`ffplan.planning._nn_kernel`). When given, the
            metric is Σ_g term_g and queries run compiled on the embeddings (``metric`` is then
            only the reference); otherwise they are vectorised NumPy calling ``metric``.
        options: the leaf and buffer sizes and the scan rounds (:class:`NearestOptions`).
        n_threads: threads of a compiled query (default: one, :mod:`ffplan._threads`; at most
            numba's). Numba's thread count is set to it once, here, for the calling thread (the
            one that queries). The answers do not depend on it: each query is answered whole by
            one thread, and a batch is cut into chunks of ``_CHUNK`` queries whatever the count.
    """

    def __init__(self, dim: int, metric: Metric, embed: Callable[[FloatArray], FloatArray],
                 groups: Sequence[int] | None = None, kinds: Sequence[str] | None = None,
                 options: NearestOptions | None = None, *, n_threads: int | None = None
                 ) -> None:
        opts = options or NearestOptions()
        self.dim = dim
        self.metric = metric
        self.embed_fn = embed
        self.groups = None if groups is None else [int(g) for g in groups]
        self.kinds = None if kinds is None else _kernel.kind_codes(list(kinds))
        if self.kinds is not None and (self.groups is None or len(self.groups) != len(self.kinds)):
            raise ValueError(f"embedding group kinds {list(kinds or [])} need one group size "
                             f"each, got groups {self.groups}")
        self._emb_scale = 0.0  # max |embedding coordinate| stored: sets the pruning slack
        self.leaf_size = opts.leaf_size
        self.buffer_size = opts.buffer_size
        self._rounds = [*opts.rounds, np.iinfo(np.int64).max]
        self.n_threads = min(plan_threads(n_threads), _MAX_THREADS)
        if self.kinds is not None:
            numba.set_num_threads(self.n_threads)
        self.states = np.empty((1024, dim))
        self.emb: FloatArray | None = None
        self.size = 0
        self._trees: list[KDTree] = []
        self._sorted = 0  # points [0, _sorted) are in KD-trees; the rest is the buffer
        self._group_matrix = np.ones((1, 1))
        self._forest: dict[str, np.ndarray] = {}  # capacity arrays behind the forest views

    # -- growth -----------------------------------------------------------------------
    def add(self, states: FloatArray) -> IntArray:
        """Store states (M, dim); returns their indices."""
        states = np.atleast_2d(states)
        m = states.shape[0]
        emb = self.embed_fn(states)
        if self.emb is None:
            self._allocate(emb)
        assert self.emb is not None
        while self.size + m > self.states.shape[0]:
            grow = self.states.shape[0]
            self.states = np.concatenate([self.states, np.empty((grow, self.dim))])
            self.emb = np.concatenate([self.emb, np.empty((grow, self.emb.shape[1]))])
        idx = np.arange(self.size, self.size + m)
        self.states[idx] = states
        self.emb[idx] = emb
        self.size += m
        if m:
            self._emb_scale = max(self._emb_scale, float(np.abs(emb).max()))
        if self.size - self._sorted >= self.buffer_size:
            ids = np.arange(self._sorted, self.size)
            while self._trees and len(self._trees[-1].ids) < 2 * len(ids):
                ids = np.concatenate([self._trees.pop().ids, ids])
            self._trees.append(build_kdtree(ids, self.emb[ids], self.leaf_size))
            self._sorted = self.size
            self._index()
        return idx

    def _allocate(self, first: FloatArray) -> None:
        """Allocate the embedding store and check the groups on the first insertion."""
        n_emb = first.shape[1]
        self.emb = np.empty((self.states.shape[0], n_emb))
        if self.groups is None:
            self.groups = [n_emb]
        if sum(self.groups) != n_emb:
            raise ValueError(f"embedding groups {self.groups} do not add up to the "
                             f"embedding's {n_emb} coordinates")
        # (E, groups) of 0/1: squared gaps @ matrix = squared gap of each group
        self._group_matrix = np.repeat(np.eye(len(self.groups)), self.groups, axis=0)
        self._gstart = np.concatenate([[0], np.cumsum(self.groups)]).astype(np.int64)
        self._scales = np.zeros(len(self.groups))
        if self.kinds is not None:
            self._scales = _kernel.group_scales(first[0], self._gstart, self.kinds)

    def _index(self) -> None:
        """Join the KD-trees into one forest: node boxes, children, leaf ranges, roots.

        Trees are only ever popped from and pushed to the end of the list, so the forest keeps
        the arrays of the unchanged leading trees in place and writes the new last tree after
        them (capacity doubles as needed): each flush costs the size of the new tree only.
        """
        assert self.emb is not None
        *kept, t = self._trees
        n_nodes = sum(len(k.lo) for k in kept)
        n_points = sum(len(k.ids) for k in kept)
        k = len(t.lo)
        first_leaf = 2**t.depth - 1
        child = 2 * np.arange(k, dtype=np.int64) + 1 + n_nodes
        child[first_leaf:] = -1
        start = np.full(k, -1, dtype=np.int64)
        end = np.full(k, -1, dtype=np.int64)
        start[first_leaf:] = t.leaf_bounds[:-1] + n_points
        end[first_leaf:] = t.leaf_bounds[1:] + n_points
        nodes = {"box": np.concatenate([t.lo, t.hi], axis=1), "left": child,
                 "leaf_start": start, "leaf_end": end,
                 "node_root": np.full(k, n_nodes, dtype=np.int64)}
        points = {"order": t.ids, "leaf_emb": self.emb[t.ids]}  # a leaf's points adjacent
        views = {name: self._put(name, n_nodes, v) for name, v in nodes.items()}
        views |= {name: self._put(name, n_points, v) for name, v in points.items()}
        n_emb = self.emb.shape[1]
        self._box, self._left = views["box"], views["left"]
        self._lo, self._hi = self._box[:, :n_emb], self._box[:, n_emb:]
        self._leaf_start, self._leaf_end = views["leaf_start"], views["leaf_end"]
        self._node_root, self._order = views["node_root"], views["order"]
        self._leaf_emb = views["leaf_emb"]
        self._roots = np.cumsum([0] + [len(k.lo) for k in kept], dtype=np.int64)
        self._descent_start = self._start_nodes()

    def _put(self, name: str, offset: int, values: np.ndarray) -> np.ndarray:
        """Write values at rows [offset, offset + len) of a forest array; a view of [0, end)."""
        end = offset + len(values)
        buf = self._forest.get(name)
        if buf is None or buf.shape[0] < end:
            grown = np.empty((max(end, 2 * (0 if buf is None else buf.shape[0])),)
                             + values.shape[1:], dtype=values.dtype)
            if buf is not None:
                grown[:offset] = buf[:offset]
            self._forest[name] = buf = grown
        buf[offset:end] = values
        return buf[:end]

    # -- queries ----------------------------------------------------------------------
    def nearest(self, queries: FloatArray, hint: IntArray | None = None
                ) -> tuple[IntArray, FloatArray]:
        """Index and distance of the exact nearest stored state for each query (Q, dim).

        Ties go to the lowest index (as a brute-force argmin would). ``hint``: per query a
        stored index likely to be close (e.g. the nearest of a new vertex's parent), or −1; it
        only speeds the search up, the answer is exact either way.
        """
        queries = np.atleast_2d(queries)
        nq = queries.shape[0]
        if self.size == 0:
            raise ValueError("nearest() on an empty set")
        best_d = np.full(nq, np.inf)
        best_i = np.full(nq, _NO_INDEX)
        if nq == 0:
            return best_i, best_d
        hint = np.full(nq, -1) if hint is None else np.asarray(hint, dtype=np.int64)
        if self.kinds is not None:
            return self._nearest_compiled(queries, hint)
        buffered = np.arange(self._sorted, self.size)
        if len(buffered):
            self._scan(queries, np.repeat(np.arange(nq), len(buffered)), np.tile(buffered, nq),
                       best_d, best_i)
        hinted = np.flatnonzero(hint >= 0)
        self._scan(queries, hinted, hint[hinted], best_d, best_i)
        if self._trees:
            self._search(queries, self.embed_fn(queries), best_d, best_i,
                         np.flatnonzero(hint < 0))
        return best_i, best_d

    def _nearest_compiled(self, queries: FloatArray, hint: IntArray
                          ) -> tuple[IntArray, FloatArray]:
        assert self.emb is not None and self.kinds is not None
        if self._trees:
            forest = (self._box, self._left, self._leaf_start, self._leaf_end,
                      self._leaf_emb, self._order, self._roots)
        else:
            empty_f, empty_i = np.empty((0, self.emb.shape[1])), np.empty(0, dtype=np.int64)
            forest = (np.empty((0, 2 * self.emb.shape[1])), empty_i, empty_i, empty_i, empty_f,
                      empty_i, empty_i)
        q_emb = np.ascontiguousarray(self.embed_fn(queries), dtype=float)
        slack = 1e-12 * (1.0 + self._emb_scale)
        return _kernel.nearest(q_emb, np.ascontiguousarray(hint), self.emb, self._sorted,
                               self.size, *forest, self._gstart, self.kinds, self._scales,
                               slack, -(-len(queries) // _CHUNK))

    def _bound(self, q_emb: FloatArray, nodes: IntArray) -> FloatArray:
        """Σ_g dist(e_g(q), box_g) for (query embedding, node) pairs."""
        gap = np.maximum(self._lo[nodes] - q_emb, 0.0) + np.maximum(q_emb - self._hi[nodes], 0.0)
        gap *= gap
        if self._group_matrix.shape[1] == 1:
            return np.sqrt(gap.sum(axis=-1))
        return np.sqrt(gap @ self._group_matrix).sum(axis=-1)

    def _start_nodes(self) -> IntArray:
        """Where descents start.

        In each tree, every node of the deepest level ≤ 4 whose distance to the leaves is even
        (descents jump two levels at a time).
        """
        nodes = []
        for root, t in zip(self._roots, self._trees, strict=True):
            level = min(4, t.depth)
            level -= (t.depth - level) % 2
            nodes.append(root + np.arange(2**level - 1, 2 ** (level + 1) - 1))
        return np.concatenate(nodes)

    def _grandchildren(self, node: IntArray) -> IntArray:
        """The four nodes two levels below each node (heap order within its tree), (M, 4)."""
        local = node - self._node_root[node]
        first = 4 * local + 3 + self._node_root[node]
        return first[:, None] + np.arange(4)

    def _search(self, queries: FloatArray, q_emb: FloatArray,
                best_d: FloatArray, best_i: IntArray, unhinted: IntArray) -> None:
        nq = len(queries)
        starts = self._descent_start
        n_start = len(starts)
        q = np.repeat(np.arange(nq), n_start)
        node = np.tile(starts, nq)
        bound = self._bound(q_emb[q], node)
        if len(unhinted):
            # 1. greedy descent from the best-bounded start node: an upper bound
            qs = unhinted
            cur = starts[np.argmin(bound.reshape(nq, n_start)[qs], axis=1)]
            while np.any(inner := self._left[cur] >= 0):
                qi = qs[inner]
                g = self._grandchildren(cur[inner])
                b = self._bound(q_emb[qi][:, None, :], g)
                cur[inner] = g[np.arange(len(qi)), np.argmin(b, axis=1)]
            self._scan_leaves(queries, qs, cur, best_d, best_i)
        # 2. every node whose bound is below the best distance so far
        leaf_q, leaf_node, leaf_bound = [], [], []
        while len(node):
            keep = bound < best_d[q]
            q, node, bound = q[keep], node[keep], bound[keep]
            is_leaf = self._left[node] < 0
            leaf_q.append(q[is_leaf])
            leaf_node.append(node[is_leaf])
            leaf_bound.append(bound[is_leaf])
            q, node = np.repeat(q[~is_leaf], 4), self._grandchildren(node[~is_leaf]).ravel()
            bound = self._bound(q_emb[q], node)
        q, node = np.concatenate(leaf_q), np.concatenate(leaf_node)
        bound = np.concatenate(leaf_bound)
        # in rounds of each query's next best-bounded leaves (ranks below 2, 8, 32, then all),
        # pruning again before each round: the first leaves usually hold the winner and
        # tighten the bound for the rest
        order = np.lexsort((bound, q))
        q, node, bound = q[order], node[order], bound[order]
        rank = np.arange(len(q)) - np.searchsorted(q, q, side="left")
        for limit in self._rounds:
            keep = bound < best_d[q]
            q, node, bound, rank = q[keep], node[keep], bound[keep], rank[keep]
            now = rank < limit
            self._scan_leaves(queries, q[now], node[now], best_d, best_i)
            later = ~now
            q, node, bound, rank = q[later], node[later], bound[later], rank[later]
            if not len(q):
                break

    def _scan_leaves(self, queries: FloatArray, q: IntArray, leaves: IntArray,
                     best_d: FloatArray, best_i: IntArray) -> None:
        """Scan the points of (query, leaf) pairs, grouped by query."""
        start, end = self._leaf_start[leaves], self._leaf_end[leaves]
        pos = concat_ranges(start, end)
        self._scan(queries, np.repeat(q, end - start), self._order[pos], best_d, best_i)

    def _scan(self, queries: FloatArray, owner: IntArray, points: IntArray,
              best_d: FloatArray, best_i: IntArray) -> None:
        """Exact distances of (owner query, point) pairs; lowers best_d / best_i in place.

        Pairs must be grouped by owner; ties go to the lowest index.
        """
        if not len(points):
            return
        d = self.metric(self.states[points], queries[owner])
        starts = np.flatnonzero(np.concatenate([[True], owner[1:] != owner[:-1]]))
        rows = owner[starts]
        mins = np.minimum.reduceat(d, starts)
        counts = np.diff(np.concatenate([starts, [len(d)]]))
        winner = np.minimum.reduceat(
            np.where(d == np.repeat(mins, counts), points, _NO_INDEX), starts)
        better = (mins < best_d[rows]) | ((mins == best_d[rows]) & (winner < best_i[rows]))
        best_d[rows[better]] = mins[better]
        best_i[rows[better]] = winner[better]
