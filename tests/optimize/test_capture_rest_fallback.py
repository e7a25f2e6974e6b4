"""A capture whose timing rests first is tried again moving over the whole of [0, t_c].

While the chaser rests at its start the target's obstacles may sweep into it; when the
optimiser fails under the rule's timing (a rest, then the motion), ``plan_path`` tries once more
with the motion starting at t = 0. A timing without a rest, and a success, are not retried.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import ffplan.optimize.planner as planner
from ffplan.optimize.capture import capture_timing_of
from ffplan.optimize.failures import NoSeedPath
from ffplan.optimize.steer import SteerResult
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import Problem, load_problem

CAPTURE = Path(__file__).resolve().parents[2] / "models" / "scenarios" / "capture"


def _problem(name: str) -> Problem:
    return load_problem(load_scenario(CAPTURE / f"{name}.toml"), n_threads=1)


def _failing_first(monkeypatch: pytest.MonkeyPatch) -> list[float | None]:
    """Make the first steer fail; record each call's capture motion_start_s."""
    real, starts = planner.steer, []

    def steer(task, seeds, options):  # type: ignore[no-untyped-def]
        starts.append(task.capture.motion_start_s)
        if len(starts) == 1:
            return SteerResult(NoSeedPath(), np.zeros(0), np.zeros((0, 2)),
                               task.goal_joints)
        return real(task, seeds, options)

    monkeypatch.setattr(planner, "steer", steer)
    return starts


def test_a_resting_timing_that_fails_is_tried_moving_from_the_start(
        monkeypatch: pytest.MonkeyPatch) -> None:
    problem = _problem("planar_spin_5")
    assert capture_timing_of(problem).start > 1.0  # the rule rests (6.1 s)
    starts = _failing_first(monkeypatch)
    steered = planner.plan_path(problem)
    assert starts == [None, 0.0]
    assert steered.success and steered.timed is not None
    # the motion starts at once: the second row already moves
    assert np.any(steered.timed.dtheta[1] != 0.0)


def test_a_timing_without_rest_is_not_tried_again(monkeypatch: pytest.MonkeyPatch) -> None:
    problem = _problem("planar_spin_2")
    assert capture_timing_of(problem).start == 0.0
    starts = _failing_first(monkeypatch)
    assert not planner.plan_path(problem).success
    assert starts == [None]


def test_the_given_motion_start_is_the_timings() -> None:
    problem = _problem("planar_spin_5")
    capture = dataclasses.replace(problem.capture, motion_start_s=2.5)
    timing = capture_timing_of(dataclasses.replace(problem, capture=capture))
    assert timing.start == 2.5 and timing.T == capture.t_c
