"""BUILD_BI-RRT (Algorithm 1), batched; EXTEND_TREE (Algorithm 2) is in :mod:`.extend`.

Tree A grows forward in time from x(0), tree B backward in time from x(t_f). Every k_bi-th
iteration extends both trees towards each other from a closest pair (Alg. 1 l. 4–9); the others
extend each tree from its nearest vertex towards a random state (l. 11–14). An extension
propagates every candidate control, drops candidates that violate joint limits or collide, and
keeps the one closest to the goal (Alg. 2).

Differences from Algorithm 1, all documented in the README:

* **Rounds.** ``batch_size`` consecutive iterations form a round whose extensions of both trees
  are propagated in one batched call. Within a round, nearest vertices are looked up in the trees
  as they were at the start of the round. ``batch_size = 1`` is Algorithm 1's order.
* **No repeated connection attempts.** The closest pairs are kept in a heap; a connection step
  pops the closest pair not tried yet. Extending the same pair twice gives the same vertices
  (the extension is deterministic), which Algorithm 1 would add again and again once d_AB stops
  improving. A round with m connection steps uses the m closest untried pairs.
* **No duplicate children.** A vertex is not expanded twice with the same control: when the best
  candidate repeats an earlier expansion of that vertex the next best is taken.

* **Matching one round late.** Each new vertex is matched against the other tree at the start
  of the next round, in the same search as that round's random goals (one search per tree and
  round instead of two), so a pair found in round r is first available for connection in round
  r + 2 instead of r + 1.

The closest pair (d_AB) is exact under the system's metric: each new vertex is matched against
the other tree with an exact nearest-neighbour query (the last round's after the loop), so the
global minimum is always among the stored pairs. n_AB is the tree size when the final closest
pair was found.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.bounds import ONE_VERTEX, Bound, bounded, check_fields
from ffplan.planning.extend import choose_candidates, extend, propagate_unexpanded
from ffplan.planning.failures import TreesStopped
from ffplan.planning.planner import (
    PlannedPath,
    PlanningProblem,
    ProgressFn,
    Solution,
    Timings,
    TreeRecord,
    need,
    path_coordinates,
)
from ffplan.planning.retrace import connected_path
from ffplan.planning.roles import PlanningSystem
from ffplan.planning.tree import Tree

# the old home of the shared types and of Alg. 2's candidate choice (kept importable)
__all__ = ["BiRRTOptions", "BiRRTPlanner", "Solution", "ProgressFn", "Timings",
           "choose_candidates"]


@dataclass(frozen=True)
class BiRRTOptions:
    """Options of the bi-directional RRT.

    Attributes:
        n_vertices: vertices per tree (n_ver).
        k_bi: every k_bi-th iteration extends the trees towards each other (0: never).
        batch_size: iterations per batched round (1: Algorithm 1's order).
        seed: seed of the random generator (same seed, same trees, bit for bit).
        max_iterations_factor: give up after this many × n_vertices iterations.
    """

    n_vertices: int = bounded(50_000, Bound(int, minimum=2, why=ONE_VERTEX))
    k_bi: int = bounded(2, Bound(int, minimum=0))
    batch_size: int = bounded(32, Bound(int, above=0))
    seed: int = bounded(1, Bound(int, minimum=0))
    max_iterations_factor: int = bounded(20, Bound(int, above=0))

    def __post_init__(self) -> None:
        check_fields(self)


class _PairHeap:
    """Closest cross-tree pairs seen so far; each is handed out for connection once."""

    def __init__(self) -> None:
        self.heap: list[tuple[float, int, int]] = []
        self.best = (np.inf, -1, -1)

    def push(self, d: FloatArray, ia: IntArray, ib: IntArray) -> bool:
        improved = False
        for dk, a, b in zip(d.tolist(), ia.tolist(), ib.tolist(), strict=True):
            heapq.heappush(self.heap, (dk, a, b))
            if dk < self.best[0]:
                self.best = (dk, a, b)
                improved = True
        return improved

    def pop(self, count: int) -> list[tuple[int, int]]:
        out: list[tuple[int, int]] = []
        while self.heap and len(out) < count:
            _, a, b = heapq.heappop(self.heap)
            out.append((a, b))
        return out


class _BiTrees:
    """One bi-RRT run: both trees, the closest pairs, the vertices still to be matched."""

    def __init__(self, system: PlanningSystem, x_start: FloatArray, x_goal: FloatArray,
                 timings: Timings) -> None:
        self.system, self.timings = system, timings
        self.a = Tree(system, x_start, +1, system.control_dim)
        self.b = Tree(system, x_goal, -1, system.control_dim)
        self.pairs = _PairHeap()
        d0 = float(system.distance(x_start, x_goal))
        self.pairs.push(np.array([d0]), np.array([0]), np.array([0]))
        self.history = [(1, d0)]  # n_AB is the size in its last entry
        # new vertices not yet matched against the other tree: matched at the start of the
        # next round, in the same search as that round's random goals (one search per tree
        # and round)
        self.pending_a = self.pending_b = np.empty(0, dtype=np.int64)

    def _match(self, tree: Tree, goals: FloatArray, other: Tree, pending: IntArray
               ) -> tuple[IntArray, bool]:
        """Nearest vertices of ``tree`` to the goals, and whether d_AB improved.

        ``other``'s pending vertices are matched in the same search and pushed as pairs.
        """
        queries = np.concatenate([goals, other.states[pending]])
        hint = np.concatenate([np.full(len(goals), -1), other.hint_other(pending)])
        idx, d = tree.nn.nearest(queries, hint)
        mine = idx[len(goals):]
        other.other_nearest[pending] = mine
        ia, ib = (mine, pending) if tree is self.a else (pending, mine)
        return idx[: len(goals)], self.pairs.push(d[len(goals):], ia, ib)

    def match_both(self, ga: FloatArray, gb: FloatArray) -> tuple[IntArray, IntArray]:
        """Both trees' searches of a round; records d_AB when it improved."""
        near_ga, better_a = self._match(self.a, ga, self.b, self.pending_b)
        near_gb, better_b = self._match(self.b, gb, self.a, self.pending_a)
        if better_a or better_b:
            self.history.append((max(self.a.size, self.b.size), self.pairs.best[0]))
        return near_ga, near_gb

    def grow_round(self, rng: np.random.Generator, n_connect: int, size: int, n_ver: int
                   ) -> None:
        """One round of ``size`` iterations, ``n_connect`` of them connection steps."""
        a, b, timings = self.a, self.b, self.timings
        connect = self.pairs.pop(n_connect)
        n_random = size - len(connect)
        t0 = time.perf_counter()
        ga, gb = self.system.sample(rng, n_random), self.system.sample(rng, n_random)
        near_ga, near_gb = self.match_both(ga, gb)
        ga_all = np.concatenate([b.states[[j for _, j in connect]], ga])
        na_all = np.concatenate([np.array([i for i, _ in connect], dtype=np.int64), near_ga])
        gb_all = np.concatenate([a.states[[i for i, _ in connect]], gb])
        nb_all = np.concatenate([np.array([j for _, j in connect], dtype=np.int64), near_gb])
        timings.nearest += time.perf_counter() - t0
        # never grow a tree past n_vertices (the last round extends only what is left)
        room_a, room_b = max(n_ver - a.size, 0), max(n_ver - b.size, 0)
        ga_all, na_all = ga_all[:room_a], na_all[:room_a]
        gb_all, nb_all = gb_all[:room_b], nb_all[:room_b]
        t0 = time.perf_counter()
        (cand_a, u_a, keys_a), (cand_b, u_b, keys_b) = propagate_unexpanded(
            self.system, [(a, na_all, 1.0), (b, nb_all, -1.0)], rng)
        timings.dynamics += time.perf_counter() - t0
        self.pending_a = extend(self.system, a, na_all, ga_all, cand_a, u_a, timings, keys_a)
        self.pending_b = extend(self.system, b, nb_all, gb_all, cand_b, u_b, timings, keys_b)


class BiRRTPlanner:
    """BUILD_BI-RRT: tree A from the start forward, tree B from the goal backward in time.

    Args:
        options: planner options (default: :class:`BiRRTOptions`'s).
    """

    def __init__(self, options: BiRRTOptions | None = None) -> None:
        self.options = options or BiRRTOptions()

    def solve(self, problem: PlanningProblem, progress: ProgressFn | None = None
              ) -> Solution:
        """Grow both trees to ``n_vertices`` (needs ``problem.system`` and ``goal_state``).

        Args:
            problem: the system, x(0) and x(t_f).
            progress: called after each round with (vertices in both trees, target, d_AB).

        Returns:
            The connected path T_AB (the shift of Alg. 1 l. 23) and the :class:`TreeRecord`
            (trees, closest pair, d_AB and its history).
        """
        system: PlanningSystem = need(problem, "system", "birrt")
        o = self.options
        rng = np.random.default_rng(o.seed)
        t_start = time.perf_counter()
        timings = Timings()
        run = _BiTrees(system, problem.start_state, need(problem, "goal_state", "birrt"), timings)
        n_ver, i_ver = o.n_vertices, 0
        while (run.a.size < n_ver or run.b.size < n_ver) and \
                i_ver < o.max_iterations_factor * n_ver:
            iters = np.arange(i_ver + 1, i_ver + o.batch_size + 1)
            n_connect = int(np.sum(iters % o.k_bi == 0)) if o.k_bi > 0 else 0
            run.grow_round(rng, n_connect, o.batch_size, n_ver)
            i_ver += o.batch_size
            if progress is not None:
                progress(run.a.size + run.b.size, 2 * n_ver, run.pairs.best[0])
        # match the last round's vertices: the closest pair is exact over both whole trees
        t0 = time.perf_counter()
        no_goals = np.empty((0, system.dim))
        run.match_both(no_goals, no_goals)
        timings.nearest += time.perf_counter() - t0
        timings.total = time.perf_counter() - t_start
        d_ab, pair_a, pair_b = run.pairs.best
        success = run.a.size >= n_ver and run.b.size >= n_ver
        failures = () if success else (TreesStopped((run.a.size, run.b.size), i_ver),)
        path = connected_path(system, run.a, run.b, pair_a, pair_b, path_coordinates(problem))
        record = TreeRecord([run.a, run.b], (pair_a, pair_b), d_ab, run.history[-1][0],
                            run.history)
        return Solution(PlannedPath(path.t, path.theta, path.t_connect), failures, i_ver,
                        timings, (record,))
