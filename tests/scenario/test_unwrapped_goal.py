"""A planar goal yaw as written: `[goal] base_attitude_unwrapped` asks for full turns."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import pytest

from ffplan.errors import ScenarioError
from ffplan.scenario import parse_scenario
from ffplan.scenario.model import scenario_toml

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"
UR5 = ROOT / "models" / "scenarios" / "ur5_capture.toml"


def _with_goal(path: Path, **goal) -> dict:
    data = tomllib.loads(path.read_text())
    data["goal"].update(goal)
    return data


def test_a_full_turn_is_wrapped_to_no_turn_unless_asked_for():
    wrapped = parse_scenario(_with_goal(PAPER, base_attitude=[2.0 * math.pi]))
    assert wrapped.goal_attitude[0] == pytest.approx(0.0, abs=1e-12)
    full = parse_scenario(_with_goal(PAPER, base_attitude=[2.0 * math.pi],
                                     base_attitude_unwrapped=True))
    assert full.goal_attitude[0] == 2.0 * math.pi
    back = parse_scenario(scenario_toml(full))  # the run's scenario.toml keeps the full turn
    assert back.goal_attitude_unwrapped and back.goal_attitude[0] == 2.0 * math.pi
    assert "base_attitude_unwrapped" not in scenario_toml(wrapped)["goal"]


def test_an_unwrapped_goal_that_is_not_a_boolean_or_not_planar_is_refused():
    with pytest.raises(ScenarioError, match=r"\[goal\] base_attitude_unwrapped: expected true "
                                            r"or false, got 'yes'"):
        parse_scenario(_with_goal(PAPER, base_attitude_unwrapped="yes"))
    with pytest.raises(ScenarioError, match=r"\[goal\] base_attitude_unwrapped: planar bases "
                                            r"only"):
        parse_scenario(_with_goal(UR5, base_attitude_unwrapped=True))
