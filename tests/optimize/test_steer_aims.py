"""The optimiser's aims beyond the hard clearances, where the path's fixed ends are closer."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ffplan.optimize.aims import aims, end_capped
from ffplan.optimize.planner import plan_path
from ffplan.optimize.steer import SteerOptions
from ffplan.run.planners import optimize_options
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import load_problem

SUITE = Path(__file__).resolve().parents[2] / "models" / "scenarios" / "suite"


def test_aims_are_lowered_only_where_an_end_is_closer_and_stay_above_the_hard_clearance():
    margins = np.array([0.02, 0.02, 0.0, 0.0, 0.01])
    own = np.array([False, False, True, True, False])
    base = aims(margins, own, SteerOptions())
    # pair 0 far at both ends; pair 1 an end at 2.2 cm (aim 2.5 cm); pair 2 a self pair
    # 1.7 mm apart at an end (aim 6.25 mm); pair 3 a self pair far; pair 4 an end at its
    # hard clearance exactly
    ends = np.array([0.3, 0.022, 0.0017, 0.2, 0.01])
    aim, accept, floor = end_capped(base, margins, ends)
    far = np.array([0, 3])
    for got, want in zip((aim, accept, floor), base, strict=True):
        np.testing.assert_array_equal(got[far], want[far])
    close = np.array([1, 2])
    assert np.all(ends[close] < base[0][close])  # the case the cap is for
    assert np.all(margins[close] < accept[close])
    assert np.all(accept[close] < aim[close])
    assert np.all(aim[close] < ends[close])
    assert np.all(floor[close] <= accept[close])
    assert aim[4] == accept[4] == margins[4]  # no room left: the hard clearance itself


@pytest.mark.slow
def test_a_goal_closer_than_the_self_aim_is_still_reached():
    """ur10_stowed_reach: the goal's forearm and wrist_2 are 1.7 mm apart (aim 6.25 mm).

    Before the aims were capped at the ends, no path could be accepted (its last sample never
    met the aim) and the planner tried every seed for more than 40 minutes.
    """
    problem = load_problem(load_scenario(SUITE / "ur10_stowed_reach.toml"), n_threads=1)
    scene = problem.scene
    q_goal = problem.chaser.neutral_q(problem.goal_joints)
    closest = min(d for _, _, d, _, _ in scene.pair_distances(q_goal))
    assert closest < SteerOptions().self_aim_m  # the goal is closer than the aim
    res = plan_path(problem, optimize_options(problem.scenario))
    assert res.success, res.reason
    assert res.report["iterations"] < 400
    assert res.report["min_clearance_m"] > 0.0
