"""summary.json's ``reason`` order: the plan's failures, then a failed arrival stage's."""

from __future__ import annotations

import numpy as np

from ffplan.optimize.failures import NoSeedPath
from ffplan.optimize.steer import SteerResult
from ffplan.planning import PlannedPath, Solution, Timings
from ffplan.planning.failures import Failure, TreesDidNotGrow
from ffplan.run.summarize import _plan_and_stage_failures
from ffplan.trajectory import ArrivalNotConverged


def _solution(*failures: Failure, steering: SteerResult | None = None) -> Solution:
    path = PlannedPath(np.zeros(2), np.zeros((2, 2)))
    records = () if steering is None else (steering,)
    return Solution(path, failures, 0, Timings(), records)


def _steering(failure: NoSeedPath | None) -> SteerResult:
    return SteerResult(failure, np.zeros(2), np.zeros((2, 2)), np.zeros(2))


def test_a_failed_arrival_stage_is_listed_apart_from_the_plans_failures():
    arrival, steer_failed = ArrivalNotConverged("exact arrival did not converge: x"), NoSeedPath()
    planner = TreesDidNotGrow()
    own, stage = _plan_and_stage_failures(
        _solution(planner, arrival, steer_failed, steering=_steering(steer_failed)))
    assert own == [planner] and stage == [arrival, steer_failed]


def test_the_optimisers_own_failure_is_the_plans():
    """Without an exact arrival before it, a steering failure is the planner's (optimize)."""
    steer_failed = NoSeedPath()
    own, stage = _plan_and_stage_failures(
        _solution(steer_failed, steering=_steering(steer_failed)))
    assert own == [steer_failed] and stage == []
