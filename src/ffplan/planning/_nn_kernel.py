"""Compiled queries of :class:`ffplan.planning.nearest.NearestNeighbors` (numba).

Used when the metric is a sum over the embedding's groups of a function of that group alone,
so that exact distances can be computed on the embeddings themselves (no Python callback per
point). Group kinds:

* ``EUCLIDEAN``: the term is ‖Δe_g‖.
* ``CIRCLE``: e_g = z·(cos ψ, sin ψ); the term is z·|wrap(Δψ)| = z·atan2(|a × b|, a·b).
* ``ROTATION``: e_g = z·R/√2 (row-major 3×3); the term is z·angle(RaᵀRb), the geodesic angle
  atan2(‖vee(M − Mᵀ)‖/2, (tr M − 1)/2) with M = RaᵀRb.

Each term is at least the group's chord ‖Δe_g‖, so the product-box bound Σ_g dist(e_g(q), B_g)
of a KD-tree node still bounds every point below it. A query scans the unsorted buffer and its
hint, then walks each KD-tree depth-first, nearer child first, skipping a node whose bound
exceeds the best distance so far by more than ``slack`` (rounding in the bound and in the exact
term can differ by a few ulps; the slack keeps the answer exact, ties included: equal distances
go to the lowest index, as a brute-force argmin would). The query kernels use NumPy's error
model (no check for a division by zero: none can occur).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ffplan._jit import cached_njit

EUCLIDEAN, CIRCLE, ROTATION = 0, 1, 2


@cached_njit(inline="always", error_model="numpy")
def _exact(x, emb, p, acc, gstart, kinds, scales):
    """Eq. 21 from the embeddings, given the squared chord of every group in ``acc``."""
    total = 0.0
    for g in range(kinds.shape[0]):
        kind = kinds[g]
        if kind == EUCLIDEAN:
            total += math.sqrt(acc[g])
        elif kind == CIRCLE:
            s = gstart[g]
            dot = x[s] * emb[p, s] + x[s + 1] * emb[p, s + 1]
            cross = x[s] * emb[p, s + 1] - x[s + 1] * emb[p, s]
            total += scales[g] * math.atan2(abs(cross), dot)
        else:
            z = scales[g]
            total += z * _rotation_angle(x, emb, p, gstart[g], 2.0 / (z * z))
    return total


@cached_njit(inline="always", error_model="numpy")
def _rotation_angle(x, emb, p, s, k):
    """Angle of RaᵀRb from embedded rows (Ra = √k·x[s:s+9] as 3×3, Rb from emb[p])."""
    tr = 0.0
    for i in range(9):
        tr += x[s + i] * emb[p, s + i]
    tr *= k
    # M = RaᵀRb, M_kl = Σ_i Ra_ik Rb_il; vee(M − Mᵀ) = 2·sin(angle)·axis
    m12 = m21 = m02 = m20 = m01 = m10 = 0.0
    for i in range(3):
        r = s + 3 * i
        a0, a1, a2 = x[r], x[r + 1], x[r + 2]
        b0, b1, b2 = emb[p, r], emb[p, r + 1], emb[p, r + 2]
        m12 += a1 * b2
        m21 += a2 * b1
        m02 += a0 * b2
        m20 += a2 * b0
        m01 += a0 * b1
        m10 += a1 * b0
    v0, v1, v2 = (m21 - m12) * k, (m02 - m20) * k, (m10 - m01) * k
    return math.atan2(0.5 * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2), 0.5 * (tr - 1.0))


@cached_njit(inline="always", error_model="numpy")
def _consider(x, emb, p, pid, acc, gstart, kinds, scales, best, slack
              ):
    """Lower best = [distance, index] by row p of emb, the point of index pid (ties: lowest).

    The chord sum Σ_g ‖Δe_g‖ (no transcendental function) bounds the distance from below; only
    a point whose bound can still win gets its exact distance.
    """
    bound = 0.0
    limit = best[0] + slack
    for g in range(acc.shape[0]):
        sq = 0.0
        for i in range(gstart[g], gstart[g + 1]):
            d = x[i] - emb[p, i]
            sq += d * d
        acc[g] = sq
        bound += math.sqrt(sq)
        if bound > limit:  # the rest only adds to it
            return
    d = _exact(x, emb, p, acc, gstart, kinds, scales)
    if d < best[0] or (d == best[0] and pid < best[1]):
        best[0] = d
        best[1] = pid


#: leaves of at most this many points are scanned in one pass per group (points innermost)
_LEAF_SCRATCH = 64


@cached_njit(inline="always", error_model="numpy")
def _scan_leaf(x, leaf_emb, order, start, end, acc, lsq, lb, gstart, kinds, scales, best,
               slack):
    """:func:`_consider` for the points [start, end) of a leaf, their chord bounds first.

    The squared chords of each group are summed for all the leaf's points in loops with the
    points innermost (the compiler runs them in vector registers), each point's terms in the
    order of :func:`_consider`; then the points are taken in turn as there, so the same
    points get their exact distance and the answer is the same.
    """
    m = end - start
    if m > lsq.shape[1]:
        for j in range(start, end):
            _consider(x, leaf_emb, j, order[j], acc, gstart, kinds, scales, best, slack)
        return
    n_groups = kinds.shape[0]
    for g in range(n_groups):
        for jj in range(m):
            lsq[g, jj] = 0.0
        for i in range(gstart[g], gstart[g + 1]):
            xi = x[i]
            for jj in range(m):
                d = xi - leaf_emb[start + jj, i]
                lsq[g, jj] += d * d
    for jj in range(m):
        lb[jj] = 0.0
    for g in range(n_groups):
        for jj in range(m):
            lb[jj] += math.sqrt(lsq[g, jj])
    for jj in range(m):
        if lb[jj] > best[0] + slack:
            continue
        for g in range(n_groups):
            acc[g] = lsq[g, jj]
        j = start + jj
        d = _exact(x, leaf_emb, j, acc, gstart, kinds, scales)
        if d < best[0] or (d == best[0] and order[j] < best[1]):
            best[0] = d
            best[1] = order[j]


@cached_njit(inline="always", error_model="numpy")
def _box_bound(x, box, node, gstart):
    """Σ_g dist(x_g, box_g) of one node (``box[node]``: its lower corner, then its upper)."""
    E = x.shape[0]
    total = 0.0
    for g in range(gstart.shape[0] - 1):
        sq = 0.0
        for i in range(gstart[g], gstart[g + 1]):
            v = x[i]
            d = max(box[node, i] - v, v - box[node, E + i], 0.0)
            sq += d * d
        total += math.sqrt(sq)
    return total


@cached_njit(boundscheck=False, parallel=True, error_model="numpy")
def nearest(q_emb, hint, emb, buf_start, buf_end, box, left, leaf_start, leaf_end,
            leaf_emb, order, roots, gstart, kinds, scales, slack, n_chunks
            ):
    """Exact nearest stored embedding for each query embedding: (indices, distances).

    ``emb`` holds the embeddings by index (the hint and the buffer rows are read there);
    ``box`` each node's bounding box, [lower corner, upper corner] (one cache line per node);
    ``leaf_emb`` the KD-trees' points in leaf order (``order``: their indices), so that a
    leaf's points are adjacent in memory. Queries are split in ``n_chunks`` chunks, run in
    parallel threads.
    """
    nq = q_emb.shape[0]
    out_i = np.empty(nq, dtype=np.int64)
    out_d = np.empty(nq)
    n_chunks = max(1, min(nq, n_chunks))
    for c in numba.prange(n_chunks):
        acc = np.empty(kinds.shape[0])
        stack_node = np.empty(256, dtype=np.int64)
        stack_bound = np.empty(256)
        lsq = np.empty((kinds.shape[0], _LEAF_SCRATCH))
        lb = np.empty(_LEAF_SCRATCH)
        best = np.empty(2)
        for qi in range(c * nq // n_chunks, (c + 1) * nq // n_chunks):
            x = q_emb[qi]
            best[0] = np.inf
            best[1] = np.iinfo(np.int64).max
            if hint[qi] >= 0:
                _consider(x, emb, hint[qi], hint[qi], acc, gstart, kinds, scales, best, slack)
            for p in range(buf_start, buf_end):
                _consider(x, emb, p, p, acc, gstart, kinds, scales, best, slack)
            for r in range(roots.shape[0]):
                stack_node[0] = roots[r]
                stack_bound[0] = _box_bound(x, box, roots[r], gstart)
                top = 1
                while top > 0:
                    top -= 1
                    node = stack_node[top]
                    if stack_bound[top] > best[0] + slack:
                        continue
                    child = left[node]
                    if child < 0:
                        _scan_leaf(x, leaf_emb, order, leaf_start[node], leaf_end[node], acc,
                                   lsq, lb, gstart, kinds, scales, best, slack)
                        continue
                    b1 = _box_bound(x, box, child, gstart)
                    b2 = _box_bound(x, box, child + 1, gstart)
                    # push the farther child first so that the nearer one is visited next
                    if b1 <= b2:
                        far, fb, near, nb = child + 1, b2, child, b1
                    else:
                        far, fb, near, nb = child, b1, child + 1, b2
                    if fb <= best[0] + slack:
                        stack_node[top] = far
                        stack_bound[top] = fb
                        top += 1
                    if nb <= best[0] + slack:
                        stack_node[top] = near
                        stack_bound[top] = nb
                        top += 1
            out_d[qi] = best[0]
            out_i[qi] = np.int64(best[1])
    return out_i, out_d


@cached_njit(boundscheck=False)
def pair_distances(a, b, gstart, kinds, scales):
    """Exact metric between rows of two embedding arrays of the same shape."""
    n_groups = kinds.shape[0]
    acc = np.empty(n_groups)
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        x = a[i]
        for g in range(n_groups):
            acc[g] = 0.0
            for j in range(gstart[g], gstart[g + 1]):
                d = x[j] - b[i, j]
                acc[g] += d * d
        out[i] = _exact(x, b, i, acc, gstart, kinds, scales)
    return out


def kind_codes(kinds: list[str]) -> np.ndarray:
    """Names ("euclidean", "circle", "rotation") to the kernel's codes."""
    table = {"euclidean": EUCLIDEAN, "circle": CIRCLE, "rotation": ROTATION}
    try:
        return np.asarray([table[k] for k in kinds], dtype=np.int64)
    except KeyError as exc:
        raise ValueError(f"unknown embedding group kind {exc.args[0]!r}; "
                         f"expected one of {sorted(table)}") from None


def group_scales(row: np.ndarray, gstart: np.ndarray, kinds: np.ndarray) -> np.ndarray:
    """Each group's ζ read from one embedding: ‖ζ·(cos, sin)‖ = ζ, ‖ζ·R/√2‖ = ζ·√1.5."""
    scales = np.zeros(len(kinds))
    for g, kind in enumerate(kinds):
        norm = float(np.linalg.norm(row[gstart[g]:gstart[g + 1]]))
        if kind == CIRCLE:
            scales[g] = norm
        elif kind == ROTATION:
            scales[g] = norm / math.sqrt(1.5)
    return scales


@cached_njit(boundscheck=False)
def _select(order, pts, axis, s, e, k):
    """Quickselect (three-way partition) of order[s:e] by key pts[·, axis].

    Afterwards the entry at k has the (k − s)-th smallest key, with keys before it ≤ and after
    it ≥ its own.
    """
    lo, hi = s, e - 1
    while lo < hi:
        a, b, c = pts[order[lo], axis], pts[order[(lo + hi) // 2], axis], pts[order[hi], axis]
        pivot = max(min(a, b), min(max(a, b), c))  # median of three
        lt, i, gt = lo, lo, hi
        while i <= gt:
            v = pts[order[i], axis]
            if v < pivot:
                order[lt], order[i] = order[i], order[lt]
                lt += 1
                i += 1
            elif v > pivot:
                order[gt], order[i] = order[i], order[gt]
                gt -= 1
            else:
                i += 1
        if k < lt:
            hi = lt - 1
        elif k > gt:
            lo = gt + 1
        else:
            return


@cached_njit(boundscheck=False)
def build_order(pts, depth):
    """Leaf order and leaf boundaries of a balanced KD-tree of ``depth`` levels.

    Level by level, each segment is split at its median (position len // 2) along its widest
    coordinate; returns (order (n,), leaf_bounds (2^depth + 1,)).
    """
    n, dim = pts.shape
    order = np.arange(n)
    bounds = np.zeros(2**depth + 1, dtype=np.int64)
    bounds[1] = n
    count = 1
    new = np.empty_like(bounds)
    for _ in range(depth):
        for j in range(count):
            s, e = bounds[j], bounds[j + 1]
            mid = s + (e - s) // 2
            new[2 * j], new[2 * j + 1] = s, mid
            if e - s > 1:
                best, axis = -1.0, 0
                for d in range(dim):
                    lo, hi = np.inf, -np.inf
                    for i in range(s, e):
                        v = pts[order[i], d]
                        lo = min(lo, v)
                        hi = max(hi, v)
                    if hi - lo > best:
                        best, axis = hi - lo, d
                _select(order, pts, axis, s, e, mid)
        count *= 2
        new[count] = n
        bounds[: count + 1] = new[: count + 1]
    return order, bounds


@cached_njit(boundscheck=False)
def node_boxes(pts, order, leaf_bounds, depth):
    """Bounding boxes (lo, hi) of every node of a KD-tree in heap order, (nodes, E) each.

    A leaf's box is that of its points ``pts[order[leaf_bounds[j]:leaf_bounds[j + 1]]]``, an
    inner node's that of its children; an empty leaf (a one-point segment split in two) takes
    its parent's box. Minima and maxima are exact: the boxes of NumPy's reductions.
    """
    E = pts.shape[1]
    n_nodes = 2 ** (depth + 1) - 1
    first_leaf = 2**depth - 1
    lo = np.full((n_nodes, E), np.inf)
    hi = np.full((n_nodes, E), -np.inf)
    for leaf in range(2**depth):
        node = first_leaf + leaf
        for p in range(leaf_bounds[leaf], leaf_bounds[leaf + 1]):
            for i in range(E):
                v = pts[order[p], i]
                lo[node, i] = min(lo[node, i], v)
                hi[node, i] = max(hi[node, i], v)
    for node in range(first_leaf - 1, -1, -1):
        for i in range(E):
            lo[node, i] = min(lo[2 * node + 1, i], lo[2 * node + 2, i])
            hi[node, i] = max(hi[2 * node + 1, i], hi[2 * node + 2, i])
    for leaf in range(2**depth):
        if leaf_bounds[leaf] == leaf_bounds[leaf + 1]:
            node = first_leaf + leaf
            for i in range(E):
                lo[node, i] = lo[(node - 1) // 2, i]
                hi[node, i] = hi[(node - 1) // 2, i]
    return lo, hi
