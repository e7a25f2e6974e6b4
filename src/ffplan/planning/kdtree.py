"""Balanced KD-trees over embedded points, with the bounding box of every node.

The nearest-neighbour search of :mod:`ffplan.planning.nearest` keeps its points in a few of
these (the logarithmic method) and prunes with the node boxes: for a sum-of-norms metric,
Σ_g dist(e_g(q), B_g) over a box B bounds the distance from q to every point under the node.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.planning import _nn_kernel as _kernel


@dataclass
class KDTree:
    """A balanced KD-tree in heap order (children of node k: 2k + 1, 2k + 2).

    Attributes:
        ids: point indices in leaf order.
        depth: levels below the root (leaves: the last 2^depth nodes).
        leaf_bounds: leaf j holds ``ids[leaf_bounds[j]:leaf_bounds[j + 1]]``.
        lo, hi: bounding box of every node (nodes, E).
    """

    ids: IntArray
    depth: int
    leaf_bounds: IntArray
    lo: FloatArray
    hi: FloatArray


def build_kdtree(ids: IntArray, pts: FloatArray, leaf_size: int) -> KDTree:
    """Balanced KD-tree of points ``pts`` (their indices ``ids``).

    Level by level, every segment is split at its median along its widest coordinate
    (compiled quickselect, :func:`ffplan.planning._nn_kernel.build_order`).
    """
    n = len(ids)
    depth = max(0, int(np.ceil(np.log2(max(n / leaf_size, 1.0)))))
    order, leaf_bounds = _kernel.build_order(np.ascontiguousarray(pts, dtype=float), depth)
    lo, hi = _kernel.node_boxes(np.ascontiguousarray(pts, dtype=float), order, leaf_bounds,
                                depth)
    return KDTree(ids[order], depth, leaf_bounds, lo, hi)


def concat_ranges(starts: IntArray, ends: IntArray) -> IntArray:
    """Concatenation of ``arange(s, e)`` for each pair, without a Python loop."""
    counts = ends - starts
    total = int(counts.sum())
    if total == 0:
        return np.empty(0, dtype=np.int64)
    offsets = np.repeat(starts - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
    return np.arange(total, dtype=np.int64) + offsets
