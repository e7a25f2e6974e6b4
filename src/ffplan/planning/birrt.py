"""BUILD_BI-RRT and EXTEND_TREE (Algorithms 1–2), batched.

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
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.planning.protocol import PlanningSystem
from ffplan.planning.tree import Tree

ProgressFn = Callable[[int, int, float], None]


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

    n_vertices: int = 50_000
    k_bi: int = 2
    batch_size: int = 32
    seed: int = 1
    max_iterations_factor: int = 20


@dataclass
class Timings:
    """Wall time (s) spent in each part of tree growth."""

    dynamics: float = 0.0
    collision: float = 0.0
    nearest: float = 0.0
    total: float = 0.0


@dataclass
class PlannerResult:
    """Outcome of tree growth.

    Attributes:
        success: both trees reached n_vertices.
        reason: why not, when ``success`` is False.
        trees: tree A (forward) and, for the bi-directional planner, tree B (backward).
        pair: closest vertices (index in A, index in B); for one tree: (selected, -1).
        d_ab: distance of the closest pair (eq. 21).
        n_ab: tree size when that pair was found.
        iterations: iterations run.
        timings: time split.
        d_ab_history: (tree size, d_AB) each time the closest pair improved.
    """

    success: bool
    reason: str
    trees: list[Tree]
    pair: tuple[int, int]
    d_ab: float
    n_ab: int
    iterations: int
    timings: Timings
    d_ab_history: list[tuple[int, float]] = field(default_factory=list)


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


def choose_candidates(
    system: PlanningSystem,
    tree: Tree,
    near: IntArray,
    cand: FloatArray,
    signs: FloatArray,
    d: FloatArray,
    timings: Timings,
) -> tuple[IntArray, IntArray]:
    """Alg. 2 l. 4–12: per row the valid candidate closest to its goal.

    Validity (limits, collision) is checked lazily: all rows test their closest candidate in
    one batched call, the rows whose pick was invalid test their next one, and so on. The pick
    is the one a full check of every candidate would give; collision queries drop from 2^n per
    extension to about one. Expansions the vertex already had (same control) are skipped.

    Returns:
        (rows, chosen candidate index per row).
    """
    n_rows, k = d.shape
    order = np.argsort(d, axis=1)
    pos = np.zeros(n_rows, dtype=np.int64)  # next position in ``order`` per row
    picks = np.full(n_rows, -1, dtype=np.int64)
    taken: set[tuple[int, bytes]] = set()  # picked in this batch (earlier rows first)
    invalid: set[tuple[int, bytes]] = set()
    active = list(range(n_rows))
    dim = cand.shape[-1]
    while active:
        proposed: dict[tuple[int, bytes], int] = {}
        trial_rows, trial_cols, waiting = [], [], []
        for r in active:
            while pos[r] < k:
                j = int(order[r, pos[r]])
                if not np.isfinite(d[r, j]):  # not propagated (expanded before) or diverged
                    pos[r] = k
                    break
                key = (int(near[r]), signs[r, j].tobytes())
                if key in tree.expanded or key in taken or key in invalid:
                    pos[r] += 1
                    continue
                if key in proposed:  # same vertex and control as an earlier row: wait for it
                    waiting.append(r)
                    break
                proposed[key] = r
                trial_rows.append(r)
                trial_cols.append(j)
                pos[r] += 1
                break
        if not trial_rows:
            break
        rr, jj = np.asarray(trial_rows), np.asarray(trial_cols)
        t0 = time.perf_counter()
        ok = system.is_valid(cand[rr, jj].reshape(-1, dim))
        timings.collision += time.perf_counter() - t0
        for key, good in zip(proposed, ok.tolist(), strict=True):
            (taken if good else invalid).add(key)
        picks[rr[ok]] = jj[ok]
        retry = set(rr[~ok].tolist()) | set(waiting)
        active = [r for r in sorted(retry) if pos[r] < k or r in waiting]
    rows = np.flatnonzero(picks >= 0)
    tree.expanded |= taken
    return rows, picks[rows]


def propagate_unexpanded(
    system: PlanningSystem, segments: list[tuple[Tree, IntArray, float]]
) -> list[tuple[FloatArray, FloatArray]]:
    """Candidates of every (tree, nearest vertices, time direction) segment in one call.

    A vertex is never expanded twice with the same control, so only the controls a vertex has
    not been expanded with are propagated; the others come back as NaN rows (about a fifth of
    the candidates of a 10,000-vertex paper run).
    """
    counts = [len(near) for _, near, _ in segments]
    total = sum(counts)
    signs = np.asarray(system.control_signs(total))
    k = signs.shape[1]
    fresh = np.ones((total, k), dtype=bool)
    row = 0
    for tree, near, _ in segments:
        if tree.expanded:
            for r, v in enumerate(near.tolist()):
                for j in range(k):
                    if (v, signs[row + r, j].tobytes()) in tree.expanded:
                        fresh[row + r, j] = False
        row += len(near)
    states = np.concatenate([tree.states[near] for tree, near, _ in segments])
    direction = np.concatenate([np.full(len(near), d) for _, near, d in segments])
    rr, jj = np.nonzero(fresh)
    cand = np.full((total, k, system.dim), np.nan)
    if rr.size:
        out, _ = system.propagate(states[rr], direction[rr], signs[rr, jj][:, None, :])
        cand[rr, jj] = out[:, 0]
    result, row = [], 0
    for c in counts:
        result.append((cand[row : row + c], signs[row : row + c]))
        row += c
    return result


def extend(
    system: PlanningSystem,
    tree: Tree,
    near: IntArray,
    goals: FloatArray,
    cand: FloatArray,
    signs: FloatArray,
    timings: Timings,
) -> IntArray:
    """Pick the best valid candidate per row and add it to ``tree``; returns new indices."""
    if cand.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    d = system.distance(cand, goals[:, None, :])
    r, j = choose_candidates(system, tree, near, cand, signs, d, timings)
    if r.size == 0:
        return np.zeros(0, dtype=np.int64)
    t0 = time.perf_counter()
    idx = tree.add(cand[r, j], near[r], signs[r, j])
    timings.nearest += time.perf_counter() - t0
    return idx


def build_birrt(
    system: PlanningSystem,
    x_start: FloatArray,
    x_goal: FloatArray,
    options: BiRRTOptions,
    progress: ProgressFn | None = None,
) -> PlannerResult:
    """Grow tree A from ``x_start`` forward and tree B from ``x_goal`` backward in time.

    Args:
        system: the planning system.
        x_start: x(0).
        x_goal: x(t_f).
        options: planner options.
        progress: called after each round with (vertices in both trees, target, d_AB).

    Returns:
        Trees, closest pair and timings.
    """
    rng = np.random.default_rng(options.seed)
    t_start = time.perf_counter()
    timings = Timings()
    n_sign = system.control_dim
    tree_a = Tree(system, x_start, +1, n_sign)
    tree_b = Tree(system, x_goal, -1, n_sign)
    pairs = _PairHeap()
    d0 = float(system.distance(x_start, x_goal))
    pairs.push(np.array([d0]), np.array([0]), np.array([0]))
    history = [(1, d0)]  # n_AB is the size in its last entry
    n_ver = options.n_vertices
    k_bi = options.k_bi
    i_ver = 0
    cap = options.max_iterations_factor * n_ver
    # new vertices not yet matched against the other tree: matched at the start of the next
    # round, in the same search as that round's random goals (one search per tree and round)
    pending_a = pending_b = np.empty(0, dtype=np.int64)

    def match(tree: Tree, goals: FloatArray, other: Tree, pending: IntArray
              ) -> tuple[IntArray, bool]:
        """Nearest vertices of ``tree`` to the goals, and whether d_AB improved.

        ``other``'s pending vertices are matched in the same search and pushed as pairs.
        """
        queries = np.concatenate([goals, other.states[pending]])
        hint = np.concatenate([np.full(len(goals), -1), other.hint_other(pending)])
        idx, d = tree.nn.nearest(queries, hint)
        mine = idx[len(goals):]
        other.other_nearest[pending] = mine
        ia, ib = (mine, pending) if tree is tree_a else (pending, mine)
        return idx[: len(goals)], pairs.push(d[len(goals):], ia, ib)

    def match_both(ga: FloatArray, gb: FloatArray) -> tuple[IntArray, IntArray]:
        """Both trees' searches of a round; records d_AB when it improved."""
        near_ga, better_a = match(tree_a, ga, tree_b, pending_b)
        near_gb, better_b = match(tree_b, gb, tree_a, pending_a)
        if better_a or better_b:
            history.append((max(tree_a.size, tree_b.size), pairs.best[0]))
        return near_ga, near_gb

    while (tree_a.size < n_ver or tree_b.size < n_ver) and i_ver < cap:
        K = options.batch_size
        iters = np.arange(i_ver + 1, i_ver + K + 1)
        n_connect = int(np.sum(iters % k_bi == 0)) if k_bi > 0 else 0
        connect = pairs.pop(n_connect)
        n_random = K - len(connect)
        t0 = time.perf_counter()
        ga, gb = system.sample(rng, n_random), system.sample(rng, n_random)
        near_ga, near_gb = match_both(ga, gb)
        ga_all = np.concatenate([tree_b.states[[b for _, b in connect]], ga])
        na_all = np.concatenate([np.array([a for a, _ in connect], dtype=np.int64), near_ga])
        gb_all = np.concatenate([tree_a.states[[a for a, _ in connect]], gb])
        nb_all = np.concatenate([np.array([b for _, b in connect], dtype=np.int64), near_gb])
        timings.nearest += time.perf_counter() - t0
        # never grow a tree past n_vertices (the last round extends only what is left)
        room_a, room_b = max(n_ver - tree_a.size, 0), max(n_ver - tree_b.size, 0)
        ga_all, na_all = ga_all[:room_a], na_all[:room_a]
        gb_all, nb_all = gb_all[:room_b], nb_all[:room_b]
        t0 = time.perf_counter()
        (cand_a, signs_a), (cand_b, signs_b) = propagate_unexpanded(
            system, [(tree_a, na_all, 1.0), (tree_b, nb_all, -1.0)])
        timings.dynamics += time.perf_counter() - t0
        pending_a = extend(system, tree_a, na_all, ga_all, cand_a, signs_a, timings)
        pending_b = extend(system, tree_b, nb_all, gb_all, cand_b, signs_b, timings)
        i_ver += K
        if progress is not None:
            progress(tree_a.size + tree_b.size, 2 * n_ver, pairs.best[0])
    # match the last round's vertices: the closest pair is exact over both whole trees
    t0 = time.perf_counter()
    no_goals = np.empty((0, system.dim))
    match_both(no_goals, no_goals)
    timings.nearest += time.perf_counter() - t0
    timings.total = time.perf_counter() - t_start
    d_ab, pair_a, pair_b = pairs.best
    success = tree_a.size >= n_ver and tree_b.size >= n_ver
    reason = "" if success else (
        f"trees stopped growing at {tree_a.size} / {tree_b.size} vertices after {i_ver}"
        " iterations: most extensions violate the limits or collide"
    )
    return PlannerResult(success, reason, [tree_a, tree_b], (pair_a, pair_b), d_ab,
                         history[-1][0], i_ver, timings, history)
