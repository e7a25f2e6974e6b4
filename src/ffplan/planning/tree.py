"""A motion tree: states, parent links, the control of each edge, and its NN index."""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.planning.expansions import Expansions
from ffplan.planning.nearest import NearestNeighbors
from ffplan.planning.roles import StateSpace


class Tree:
    """Vertices grown from one root, forward (direction +1) or backward (−1) in time.

    Args:
        space: the state space (metric, embedding and its spec).
        root: root state (dim,).
        direction: +1 for a tree grown forward in time, −1 backward.
        control_dim: length of the stored control of an edge.
    """

    def __init__(self, space: StateSpace, root: FloatArray, direction: int, control_dim: int
                 ) -> None:
        self.direction = direction
        spec = space.embedding
        self.nn = NearestNeighbors(space.dim, space.distance, space.embed, spec.groups,
                                   spec.kinds, n_threads=spec.n_threads)
        self.parents = np.full(1024, -1, dtype=np.int64)
        # per vertex: its nearest vertex in the other tree when it was added (the other root
        # for the root); a child's search in the other tree starts from its parent's
        self.other_nearest = np.zeros(1024, dtype=np.int64)
        self.controls = np.zeros((1024, control_dim))
        self.nn.add(np.asarray(root, dtype=float)[None, :])
        # candidates propagated, controls expanded (no duplicate children), candidates invalid
        self.expansions = Expansions(space.dim)

    @property
    def size(self) -> int:
        """Number of vertices."""
        return self.nn.size

    @property
    def states(self) -> FloatArray:
        """Vertex states (size, dim)."""
        return self.nn.states[: self.size]

    def add(self, states: FloatArray, parents: IntArray, controls: FloatArray) -> IntArray:
        """Add vertices with their parents and edge controls; returns their indices."""
        start = self.size
        need = start + states.shape[0]
        while need > self.parents.shape[0]:
            self.parents = np.concatenate([self.parents, np.full(self.parents.shape[0], -1)])
            self.controls = np.concatenate([self.controls, np.zeros_like(self.controls)])
            self.other_nearest = np.concatenate([self.other_nearest,
                                                 np.zeros_like(self.other_nearest)])
        idx = self.nn.add(states)
        self.parents[start:need] = parents
        self.controls[start:need] = controls
        return idx

    def hint_other(self, vertices: IntArray) -> IntArray:
        """For new vertices: their parents' nearest vertices in the other tree."""
        return self.other_nearest[self.parents[vertices]]

    def path_to_root(self, index: int) -> IntArray:
        """Vertex indices from ``index`` back to the root (inclusive)."""
        path = [index]
        parents = self.parents
        while parents[path[-1]] >= 0:
            path.append(int(parents[path[-1]]))
        return np.asarray(path, dtype=np.int64)

    def arrays(self) -> dict[str, FloatArray | IntArray]:
        """The tree as plain arrays (states, parents, controls)."""
        n = self.size
        return {
            "states": self.states.copy(),
            "parents": self.parents[:n].copy(),
            "controls": self.controls[:n].copy(),
        }
