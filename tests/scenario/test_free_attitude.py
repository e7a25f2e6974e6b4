"""A capture without ``[goal] base_attitude``: the satellite's attitude at t_c is free (issue 25).

The problem takes the attitude the straight joint path to the grasp leaves (a fixed point of
the inverse kinematics at that attitude), so the plan starts with no attitude gap; a
point-to-point goal still needs its attitude.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ffplan.errors import ScenarioError
from ffplan.robot.kinematics import BatchKinematics
from ffplan.run.plan import plan
from ffplan.scenario import parse_scenario, scenario_toml
from ffplan.scenario.problem import load_problem
from ffplan.simulation.replay import final_attitude

UR5 = Path(__file__).resolve().parents[2] / "models" / "scenarios" / "capture" / "ur5_spin_3.toml"


def _free() -> dict[str, Any]:
    data = tomllib.loads(UR5.read_text())
    del data["goal"]["base_attitude"]
    return data


def test_a_point_to_point_goal_still_needs_its_attitude() -> None:
    data = _free()
    del data["target"], data["goal"]["capture_time"]
    data["obstacles"] = [ob for ob in data["obstacles"] if ob.get("on") != "target"]
    data["goal"]["end_effector"] = [1.3, 0.1, -0.1]
    for key in [k for k in data["tolerance"] if k.startswith("capture_")]:
        del data["tolerance"][key]
    with pytest.raises(ScenarioError, match=r"\[goal\] base_attitude: missing \(required\)"):
        parse_scenario(data, UR5)


def test_the_free_attitude_is_the_straight_paths_and_the_capture_plans() -> None:
    sc = parse_scenario(_free(), UR5)
    assert sc.goal_attitude_free and "base_attitude" not in scenario_toml(sc)["goal"]
    problem = load_problem(sc, n_threads=1)
    chaser, kind = problem.chaser, problem.chaser.kind
    # the fixed point: the straight joint path to the goal joints leaves the goal attitude
    s = np.linspace(0.0, 1.0, 4001)[:, None]
    path = problem.start_joints + s * (problem.goal_joints - problem.start_joints)
    end = final_attitude(BatchKinematics(chaser.model, kind), path[None],
                         kind.element(problem.start_att))
    assert kind.error_deg(kind.element(np.asarray(end).reshape(-1)),
                          kind.element(problem.goal_att)) < 1e-6
    # and it is not the start's: the arm's motion turned the satellite
    assert kind.error_deg(kind.element(problem.start_att), kind.element(problem.goal_att)) > 0.5
    outcome = plan(sc, n_threads=1)
    summary = outcome.summary
    assert summary.success and summary.straight_path_gap_deg < 1e-6
    assert summary.capture is not None and summary.capture.base_attitude_free
    # the scenario as run reads back to the same goal (verify rebuilds it)
    again = load_problem(parse_scenario(scenario_toml(sc), UR5), n_threads=1)
    assert np.array_equal(again.goal_att, problem.goal_att)


def test_a_free_attitude_is_the_one_the_plan_reaches(tmp_path: Path) -> None:
    """The planar capture's straight joint path meets the paper's obstacle: the plan detours,
    and with the attitude free it ends at its own attitude, not the straight path's."""
    from ffplan.run.rundir import write_run
    from ffplan.run.verify import verify_run

    where = UR5.parent / "planar_spin_2.toml"
    data = tomllib.loads(where.read_text())
    del data["goal"]["base_attitude"]
    sc = parse_scenario(data, where)
    nominal = load_problem(sc, n_threads=1)
    outcome = plan(sc, n_threads=1)
    summary = outcome.summary
    assert summary.success, summary.reason
    kind = nominal.chaser.kind
    reached = kind.element(outcome.problem.goal_att)
    assert kind.error_deg(reached, kind.element(nominal.goal_att)) > 0.1  # not the nominal
    assert kind.error_deg(reached, outcome.replay.att[-1]) == 0.0
    assert summary.capture is not None and summary.capture.base_attitude_free
    v = verify_run(write_run(outcome, tmp_path / "run"), forward=True)
    assert v.ok and v.report["forward_base_attitude_error_deg"] < 1e-3
