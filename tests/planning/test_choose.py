"""Lazy candidate validation picks what checking every candidate would pick (Alg. 2 l. 4–12)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from tests.planning.toy import DoubleIntegrator

from ffplan.planning.extend import choose_candidates
from ffplan.planning.planner import Timings
from ffplan.planning.tree import Tree


class CountingSystem(DoubleIntegrator):
    """The toy system, counting how many states its validity check saw."""

    def __init__(self) -> None:
        super().__init__()
        self.checked = 0

    def is_valid(self, s):  # type: ignore[no-untyped-def]
        s = np.atleast_2d(s)
        self.checked += s.shape[0]
        return super().is_valid(s)


def reference(system, tree, near, cand, signs, d):  # type: ignore[no-untyped-def]
    """Alg. 2 row by row: every candidate checked, then the closest valid unexpanded one."""
    n, k, dim = cand.shape
    valid = system.is_valid(cand.reshape(-1, dim)).reshape(n, k)
    dd = np.where(valid, d, np.inf)
    expanded: set[tuple[int, bytes]] = set()
    rows, picks = [], []
    for r in range(n):
        for j in np.argsort(dd[r], kind="stable"):
            key = (int(near[r]), signs[r, j].tobytes())
            done = tree.expansions.is_expanded(tree.expansions.key(int(near[r]), signs[r, j]))
            if not np.isfinite(dd[r, j]) or done or key in expanded:
                continue
            expanded.add(key)
            rows.append(r)
            picks.append(int(j))
            break
    return rows, picks


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_lazy_choice_equals_full_check_one_row(seed: int) -> None:
    system = CountingSystem()
    rng = np.random.default_rng(seed)
    root = np.array([0.5, 0.1, 0.0, 0.0])
    tree = Tree(system, root, +1, 2)
    states = rng.uniform(0, 1, size=(1, 4))
    states[:, 2:] = rng.uniform(-3, 3, size=(1, 2))  # fast: many candidates leave the box
    cand, signs = system.propagate(states, np.ones(1), system.draw_controls(rng, 1))
    goal = system.sample(rng, 1)
    d = system.distance(cand, goal[:, None, :])
    if rng.random() < 0.5:  # some controls of this vertex were expanded before
        tree.expansions.mark_expanded([tree.expansions.key(0, signs[0, int(rng.integers(4))])])
    want = reference(system, tree, np.zeros(1, dtype=np.int64), cand, signs, d)
    system.checked = 0
    rows, picks = choose_candidates(system, tree, np.zeros(1, dtype=np.int64), cand, signs, d,
                                    Timings())
    assert (list(rows), list(picks)) == want
    assert system.checked <= 4


def test_batch_never_picks_the_same_vertex_and_control_twice() -> None:
    system = CountingSystem()
    tree = Tree(system, np.array([0.5, 0.1, 0.0, 0.0]), +1, 2)
    rng = np.random.default_rng(1)
    states = np.repeat(tree.states[:1], 12, axis=0)  # 12 rows extend the root
    cand, signs = system.propagate(states, np.ones(12), system.draw_controls(rng, 12))
    goals = system.sample(rng, 12)
    d = system.distance(cand, goals[:, None, :])
    rows, picks = choose_candidates(system, tree, np.zeros(12, dtype=np.int64), cand, signs, d,
                                    Timings())
    keys = [signs[r, j].tobytes() for r, j in zip(rows, picks, strict=True)]
    assert len(keys) == len(set(keys))
    assert len(keys) == int(system.is_valid(cand[0]).sum())  # every valid control used once
    assert all(system.is_valid(cand[rows, picks]))
