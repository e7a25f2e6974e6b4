"""The one-directional RRT baseline of section 5: one tree from x(0), random extensions only.

After n_ver vertices the vertex chosen by the problem's goal score (the end-effector distance
to the target for the chaser) ends the trajectory. Its final attitude is whatever it happens
to be: the point of Table III.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ffplan.planning.extend import extend, propagate_unexpanded
from ffplan.planning.failures import TreesStopped
from ffplan.planning.planner import (
    PlannedPath,
    PlanningProblem,
    ProgressFn,
    ScoreFn,
    Solution,
    Timings,
    TreeRecord,
    need,
    path_coordinates,
)
from ffplan.planning.retrace import branch_path
from ffplan.planning.roles import PlanningSystem
from ffplan.planning.tree import Tree


@dataclass(frozen=True)
class RRTOptions:
    """Options of the one-directional RRT.

    Attributes:
        n_vertices: vertices of the tree (the paper: 65,000).
        batch_size: extensions propagated per batched call.
        seed: seed of the random generator (same seed, same tree, bit for bit).
        max_iterations_factor: give up after this many × n_vertices iterations.
    """

    n_vertices: int = 65_000
    batch_size: int = 32
    seed: int = 1
    max_iterations_factor: int = 20


class RRTPlanner:
    """Grow one tree forward in time towards random states; end at the best-scoring vertex.

    Args:
        options: planner options (default: :class:`RRTOptions`'s).
    """

    def __init__(self, options: RRTOptions | None = None) -> None:
        self.options = options or RRTOptions()

    def solve(self, problem: PlanningProblem, progress: ProgressFn | None = None
              ) -> Solution:
        """Grow the tree (needs ``problem.system`` and ``problem.goal_score``).

        Args:
            problem: the system, x(0) and the goal score (lower is better, evaluated on all
                vertex states at the end, (M, dim) → (M,)).
            progress: called after each round with (vertices, target, nan).

        Returns:
            The path to the best vertex and the :class:`TreeRecord` (``pair`` = (best
            vertex, −1), ``d_ab`` = its score).
        """
        system: PlanningSystem = need(problem, "system", "rrt")
        score: ScoreFn = need(problem, "goal_score", "rrt")
        o = self.options
        rng = np.random.default_rng(o.seed)
        t0 = time.perf_counter()
        timings = Timings()
        tree = Tree(system, problem.start_state, +1, system.control_dim)
        n_vertices, it = o.n_vertices, 0
        while tree.size < n_vertices and it < o.max_iterations_factor * n_vertices:
            k = min(o.batch_size, n_vertices - tree.size)
            t1 = time.perf_counter()
            goals = system.sample(rng, k)
            near = tree.nn.nearest(goals)[0]
            timings.nearest += time.perf_counter() - t1
            t1 = time.perf_counter()
            ((cand, controls, keys),) = propagate_unexpanded(system, [(tree, near, 1.0)], rng)
            timings.dynamics += time.perf_counter() - t1
            extend(system, tree, near, goals, cand, controls, timings, keys)
            it += k
            if progress is not None:
                progress(tree.size, n_vertices, float("nan"))
        scores = score(tree.states)
        best = int(np.argmin(scores))
        timings.total = time.perf_counter() - t0
        failures = () if tree.size >= n_vertices else (TreesStopped((tree.size,)),)
        path = branch_path(system, tree, best, path_coordinates(problem))
        record = TreeRecord([tree], (best, -1), float(scores[best]), tree.size)
        return Solution(PlannedPath(path.t, path.theta), failures, it, timings, (record,))
