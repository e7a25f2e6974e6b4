"""Same scenario, same trees and plan, bit for bit, on one thread and on two (issue 22).

The batched calls split their work over the threads (Pinocchio's pools, numba's parallel
nearest-neighbour queries); nothing they return may depend on how it was split.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tests.planning.toy import trees

from ffplan.planning import BiRRTPlanner
from ffplan.run.plan import plan
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import load_problem

SCENARIOS = Path(__file__).resolve().parents[2] / "models" / "scenarios"


def _without_clock(summary):
    """A summary without its wall-clock fields (``*time_s``, ``*times_s``, ``timings_s``)."""
    if not isinstance(summary, dict):
        return summary
    return {k: _without_clock(v) for k, v in summary.items()
            if not k.endswith(("time_s", "times_s", "timings_s"))}


def _trees(name: str, n_threads: int, **overrides):
    sc = load_scenario(SCENARIOS / name).with_overrides(**overrides)
    problem = load_problem(sc, n_threads=n_threads)
    assert problem.system.propagator.n_threads == n_threads
    assert problem.scene.n_threads == n_threads
    result = BiRRTPlanner(sc.planner.tree).solve(
        problem)
    assert all(t.nn.n_threads == n_threads for t in trees(result).trees)
    return result


# large batches: few synchronised calls, so two threads stay quick on a busy machine
@pytest.mark.parametrize(("name", "n_vertices", "batch_size"),
                         [("paper_planar.toml", 600, 64), ("ur5_capture.toml", 100, 32)])
def test_trees_are_bit_identical_on_one_thread_and_two(name, n_vertices, batch_size):
    one, two = (_trees(name, k, n_vertices=n_vertices, batch_size=batch_size) for k in (1, 2))
    assert one.success and two.success
    for a, b in zip(trees(one).trees, trees(two).trees, strict=True):
        assert a.size == b.size == n_vertices
        assert np.array_equal(a.nn.states[: a.size], b.nn.states[: b.size])
        assert np.array_equal(a.parents[: a.size], b.parents[: b.size])
        assert np.array_equal(a.controls[: a.size], b.controls[: b.size])
    assert (trees(one).d_ab, trees(one).n_ab, trees(one).pair, one.iterations) == \
        (trees(two).d_ab, trees(two).n_ab, trees(two).pair, two.iterations)
    assert trees(one).d_ab_history == trees(two).d_ab_history


def test_a_plan_is_bit_identical_on_one_thread_and_two():
    # the paper's plan (no exact arrival, no steering: those are tested in tests/optimize)
    sc = load_scenario(SCENARIOS / "paper_planar.toml").with_overrides(
        n_vertices=600, batch_size=64, exact_arrival=False)
    one, two = (plan(sc, n_threads=k) for k in (1, 2))
    for field in ("t", "theta", "dtheta", "ddtheta", "tau"):
        assert np.array_equal(getattr(one.trajectory, field), getattr(two.trajectory, field))
    assert len(one.trajectory.t) > 10
    s1, s2 = one.summary.to_json(), two.summary.to_json()
    assert s1["d_ab"] > 0 and s1["n_ab"] > 1
    assert _without_clock(s1) == _without_clock(s2)
