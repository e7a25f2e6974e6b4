"""A tree's expansions: keys, and stored candidates and verdicts that change nothing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tests.planning.toy import trees

from ffplan.planning import BiRRTPlanner
from ffplan.planning import tree as tree_module
from ffplan.planning.expansions import EXPANDED, UNKNOWN, Expansions
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import load_problem

SCENARIOS = Path(__file__).resolve().parents[2] / "models" / "scenarios"


def test_keys_tell_vertices_and_controls_apart() -> None:
    e = Expansions(dim=3)
    signs = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])
    broadcast = e.keys(np.array([0, 5, 5]), np.broadcast_to(signs, (3, 4, 2)))
    copied = e.keys(np.array([0, 5, 5]), np.array(np.broadcast_to(signs, (3, 4, 2))))
    assert np.array_equal(broadcast, copied)
    assert len(set(broadcast[:2].ravel().tolist())) == 8  # two vertices x four controls
    assert np.array_equal(broadcast[1], broadcast[2])
    shuffled = e.keys(np.array([5]), signs[None, ::-1])
    assert np.array_equal(shuffled[0], broadcast[1][::-1])
    assert e.key(5, signs[2]) == broadcast[1, 2]
    assert np.all(e.status(broadcast) == UNKNOWN)
    e.store(broadcast[1, :2], np.arange(6.0).reshape(2, 3))
    e.mark_expanded([int(broadcast[0, 3])])
    status = e.status(broadcast)
    assert status[1, 0] == 0 and status[2, 1] == 1 and status[0, 3] == EXPANDED
    got = e.candidates(status)
    assert np.array_equal(got[2, :2], np.arange(6.0).reshape(2, 3))
    assert np.all(np.isnan(got[0])) and e.is_expanded(int(broadcast[0, 3]))


def test_candidates_beyond_the_memory_are_not_stored() -> None:
    e = Expansions(dim=3, max_bytes=2 * 3 * 8)  # room for two candidates
    keys = e.keys(np.array([0]), np.eye(3)[None])[0]
    e.store(keys, np.ones((3, 3)))
    assert e.status(keys).tolist() == [0, 1, UNKNOWN]
    e.store(keys[2:], np.ones((1, 3)))
    assert e.status(keys).tolist() == [0, 1, UNKNOWN]


class _Forgetful(Expansions):
    """Expansions that keep nothing but the children: every candidate propagated again and
    every verdict computed again (the planner before candidates were stored)."""

    def __init__(self, dim: int) -> None:
        super().__init__(dim, max_bytes=0)

    def begin_batch(self) -> int:
        self.tables()[1][:] = 0  # no verdict of an earlier batch is known
        return super().begin_batch()


def _trees(name: str, n_vertices: int):  # type: ignore[no-untyped-def]
    sc = load_scenario(SCENARIOS / name).with_overrides(n_vertices=n_vertices)
    problem = load_problem(sc, n_threads=1)
    result = BiRRTPlanner(sc.planner.tree).solve(
        problem)
    return result, problem.system.propagator.evaluations


def _little_memory(dim: int) -> Expansions:
    return Expansions(dim, max_bytes=200 * 8 * dim)  # 200 candidates, then none stored


@pytest.mark.parametrize(("name", "n_vertices"),
                         [("paper_planar.toml", 1500), ("ur5_capture.toml", 150)])
@pytest.mark.parametrize("other", [_Forgetful, _little_memory], ids=["forgetful", "full"])
def test_stored_candidates_and_verdicts_give_the_trees_of_propagating_again(
        name: str, n_vertices: int, other, monkeypatch: pytest.MonkeyPatch) -> None:
    stored, evaluations = _trees(name, n_vertices)
    monkeypatch.setattr(tree_module, "Expansions", other)
    again, evaluations_again = _trees(name, n_vertices)
    assert evaluations < evaluations_again  # vertices were extended again
    for a, b in zip(trees(stored).trees, trees(again).trees, strict=True):
        assert a.size == b.size == n_vertices
        assert np.array_equal(a.states, b.states)
        assert np.array_equal(a.parents[: a.size], b.parents[: b.size])
        assert np.array_equal(a.controls[: a.size], b.controls[: b.size])
    a, b = trees(stored), trees(again)
    assert (a.d_ab, a.n_ab, a.pair) == (b.d_ab, b.n_ab, b.pair)
