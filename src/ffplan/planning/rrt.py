"""The one-directional RRT baseline of section 5: one tree from x(0), random extensions only.

After n_ver vertices the vertex chosen by a caller-supplied score (the end-effector distance to
the target for the chaser) ends the trajectory. Its final attitude is whatever it happens to be:
the point of Table III.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ffplan._types import FloatArray
from ffplan.planning.birrt import PlannerResult, ProgressFn, Timings, extend, propagate_unexpanded
from ffplan.planning.protocol import PlanningSystem
from ffplan.planning.tree import Tree


def build_rrt(
    system: PlanningSystem,
    x_start: FloatArray,
    n_vertices: int,
    score: Callable[[FloatArray], FloatArray],
    *,
    seed: int = 1,
    batch_size: int = 32,
    progress: ProgressFn | None = None,
    max_iterations_factor: int = 20,
) -> PlannerResult:
    """Grow one tree forward in time towards random states; pick the best-scoring vertex.

    Args:
        system: the planning system.
        x_start: x(0).
        n_vertices: vertices of the tree (the paper: 65,000).
        score: lower is better, evaluated on all vertex states at the end (M, dim) → (M,).
        seed: random seed.
        batch_size: extensions propagated per batched call.
        progress: called after each round with (vertices, target, best score so far = nan).
        max_iterations_factor: give up after this many × n_vertices iterations.
    """
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    timings = Timings()
    tree = Tree(system, x_start, +1, system.control_dim)
    it = 0
    while tree.size < n_vertices and it < max_iterations_factor * n_vertices:
        k = min(batch_size, n_vertices - tree.size)
        t1 = time.perf_counter()
        goals = system.sample(rng, k)
        near = tree.nn.nearest(goals)[0]
        timings.nearest += time.perf_counter() - t1
        t1 = time.perf_counter()
        ((cand, signs),) = propagate_unexpanded(system, [(tree, near, 1.0)])
        timings.dynamics += time.perf_counter() - t1
        extend(system, tree, near, goals, cand, signs, timings)
        it += k
        if progress is not None:
            progress(tree.size, n_vertices, float("nan"))
    scores = score(tree.states)
    best = int(np.argmin(scores))
    timings.total = time.perf_counter() - t0
    ok = tree.size >= n_vertices
    reason = "" if ok else f"the tree stopped growing at {tree.size} vertices"
    return PlannerResult(ok, reason, [tree], (best, -1), float(scores[best]), tree.size, it,
                         timings)
