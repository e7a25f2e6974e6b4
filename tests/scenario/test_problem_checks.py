"""Checks of start and goal against the model: a goal the start already meets is refused.

Issue 20, item 10: ``[goal] joints`` equal to the start planned as a success of 4.3e-12 s with
torques of 1.3e13 N·m. No motion has no duration to scale: it is refused, naming the goal.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ffplan.errors import ScenarioError
from ffplan.scenario import parse_scenario
from ffplan.scenario.problem import load_problem

START = [0.982, -2.608]


def _scenario(goal: dict[str, object]) -> object:
    return parse_scenario({"robot": {"model": "paper_planar_2dof"},
                           "start": {"joints": START, "base_attitude": [0.0]},
                           "goal": goal, "planner": {"n_vertices": 10}},
                          Path("/tmp/s.toml"))


def test_a_goal_of_the_start_joints_and_attitude_is_refused():
    with pytest.raises(ScenarioError, match=r"s\.toml: \[goal\] joints: the start already "
                                            r"meets the goal .* no motion to plan"):
        load_problem(_scenario({"joints": START, "base_attitude": [0.0]}))


def test_a_goal_within_the_tolerances_of_the_start_is_refused():
    # 0.2 deg of attitude: within the default 0.5 deg tolerance
    with pytest.raises(ScenarioError, match="already meets the goal"):
        load_problem(_scenario({"joints": START, "base_attitude": [np.radians(0.2)]}))


def test_the_start_joints_with_another_attitude_are_a_motion_to_plan():
    """Joints that come back where they were can still turn the satellite (eq. 18)."""
    problem = load_problem(_scenario({"joints": START, "base_attitude": [0.349]}))
    assert np.allclose(problem.goal_joints, START)
