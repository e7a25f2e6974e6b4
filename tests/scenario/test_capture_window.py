"""``[goal] capture_window``: the capture time chosen by the planner (issue 25).

The window's evenly spaced times are tried earliest first; the plan is the first that keeps
every tolerance and limit, and the run's scenario holds its ``capture_time``.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ffplan.errors import ScenarioError
from ffplan.run.plan import plan
from ffplan.run.window import CAPTURE_CANDIDATES, CAPTURE_REFINEMENTS, capture_times
from ffplan.scenario import parse_scenario, scenario_toml

UR5 = Path(__file__).resolve().parents[2] / "models" / "scenarios" / "capture" / "ur5_spin_3.toml"


def _ur5(**goal: Any) -> dict[str, Any]:
    data = tomllib.loads(UR5.read_text())
    del data["goal"]["capture_time"]
    data["goal"].update(goal)
    return data


@pytest.mark.parametrize(("change", "message"), [
    ({"capture_window": [2.0, 8.0], "capture_time": 5.0}, r"\[goal\] capture_window: not with "
     r"\[goal\] capture_time"),
    ({"capture_window": [8.0, 2.0]}, r"\[goal\] capture_window: expected \[earliest, latest\]"),
    ({"capture_window": [0.0, 2.0]}, r"\[goal\] capture_window: "),
    ({"capture_window": [2.0, 1e4]}, r"\[goal\] capture_window: "),
    ({"capture_window": [2.0]}, r"\[goal\] capture_window: expected 2 values"),
    ({"capture_window": "soon"}, r"\[goal\] capture_window: expected a list of numbers"),
])
def test_bad_windows_are_refused_naming_the_key(change: dict[str, Any], message: str) -> None:
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(_ur5(**change), UR5)


def test_a_window_needs_a_target() -> None:
    data = _ur5(capture_window=[2.0, 8.0])
    del data["target"]
    data["obstacles"] = [ob for ob in data["obstacles"] if ob.get("on") != "target"]
    data["goal"]["end_effector"] = [1.3, 0.1, -0.1]  # a point-to-point goal instead
    with pytest.raises(ScenarioError, match=r"\[goal\] capture_window: needs a \[target\]"):
        parse_scenario(data, UR5)


def test_window_reads_back_and_lists_its_candidates() -> None:
    sc = parse_scenario(_ur5(capture_window=[2.0, 10.0]), UR5)
    assert sc.capture_window_s == (2.0, 10.0)
    assert scenario_toml(sc)["goal"]["capture_window"] == [2.0, 10.0]
    times = capture_times((2.0, 10.0))
    assert times.size == CAPTURE_CANDIDATES and times[0] == 2.0 and times[-1] == 10.0
    assert np.all(np.diff(times) > 0)


def _plans(t_c: float) -> bool:
    return plan(parse_scenario(_ur5(capture_time=t_c), UR5), n_threads=1).summary.success


def test_the_earliest_time_that_plans_is_chosen() -> None:
    """At 1 s the UR5's joint rates exceed its limits; the window's next time plans, and the
    bisections between them find an earlier one."""
    window = (1.0, 10.0)
    assert not _plans(window[0])
    outcome = plan(parse_scenario(_ur5(capture_window=list(window)), UR5), n_threads=1)
    summary = outcome.summary
    assert summary.success
    report = summary.capture
    assert report is not None and report.tried_s is not None
    times = capture_times(window)
    tried = report.tried_s
    assert tried[:2] == (times[0], times[1]) and report.window_s == window
    assert len(tried) == 2 + CAPTURE_REFINEMENTS  # the bisections between 1 s and 3.25 s
    assert all(times[0] < t < times[1] for t in tried[2:])
    chosen = report.t_c_s
    assert times[0] < chosen <= times[1]
    # the chosen time is the earliest tried that planned: every earlier one tried failed
    assert chosen == min(t for t in tried if t >= chosen)
    failed_before = [t for t in tried if t < chosen]
    assert failed_before and not _plans(max(failed_before))
    assert report.relative_position_m <= 1e-3 and report.relative_velocity_m_s <= 1e-3
    # the run's scenario is the chosen time's: verify replays that capture
    run = outcome.problem.scenario
    assert run.capture_window_s is None and run.capture_time_s == pytest.approx(chosen)
    assert outcome.trajectory.t[-1] == pytest.approx(chosen, abs=1e-9)
