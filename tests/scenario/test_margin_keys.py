"""The margins of a scenario: hard clearances per obstacle and for self pairs, the soft one."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from ffplan.errors import InfeasibleStartError, ScenarioError
from ffplan.scenario import parse_scenario
from ffplan.scenario.model import scenario_toml
from ffplan.scenario.problem import load_problem

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"


def _paper(**changes) -> dict:
    data = tomllib.loads(PAPER.read_text())
    for section, values in changes.items():
        if section == "obstacle":
            data["obstacles"][0].update(values)
        else:
            data.setdefault(section, {}).update(values)
    return data


def test_margin_keys_are_read_and_written_back():
    sc = parse_scenario(_paper(planner={"clearance": 0.02, "self_clearance": 0.004,
                                        "desired_clearance": 0.05},
                               obstacle={"clearance": 0.001}))
    assert sc.planner.collision.margin_m == 0.02
    assert sc.planner.collision.self_margin_m == 0.004
    assert sc.planner.desired_clearance_m == 0.05
    assert sc.obstacles[0].clearance_m == 0.001
    again = parse_scenario(scenario_toml(sc))
    assert again.obstacles[0].clearance_m == 0.001
    assert again.planner.desired_clearance_m == 0.05
    assert again.planner.collision.self_margin_m == 0.004


@pytest.mark.parametrize(("changes", "key"), [
    ({"obstacle": {"clearance": -0.01}}, "[obstacles #1] clearance"),
    ({"obstacle": {"clearance": "far"}}, "[obstacles #1] clearance"),
    ({"planner": {"self_clearance": -1.0}}, "[planner] self_clearance"),
    ({"planner": {"desired_clearance": 0.0}}, "[planner] desired_clearance"),
])
def test_bad_margins_name_their_key(changes, key):
    with pytest.raises(ScenarioError, match=key.replace("[", r"\[").replace("]", r"\]")):
        parse_scenario(_paper(**changes))


def test_the_obstacle_clearance_decides_its_pairs_margin_and_the_start_check():
    # the paper's start keeps 12.5 cm from its obstacle: a 20 cm keep-out around it refuses the
    # start and names the pair
    problem = load_problem(parse_scenario(_paper(obstacle={"clearance": 0.002})), n_threads=1)
    assert set(problem.scene.pair_margins) == {0.002}
    with pytest.raises(InfeasibleStartError, match=r"\[start\].*obstacle_1 \(0\.125 m < 0\.2 m\)"):
        load_problem(parse_scenario(_paper(obstacle={"clearance": 0.2})), n_threads=1)


@pytest.mark.slow
def test_a_plan_keeps_an_obstacles_own_clearance_along_its_motion(tmp_path):
    data = _paper(planner={"algorithm": "optimize", "clearance": 0.01},
                  obstacle={"clearance": 0.04})
    scenario = tmp_path / "keep_out.toml"
    import tomli_w

    scenario.write_text(tomli_w.dumps(data))
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "ffplan", "plan", str(scenario), "-o", str(out),
                           "--quiet"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] and summary["collision_free"]
    block = summary["clearance"]
    assert block["proven"] and block["method"] == "continuous"
    (obstacle,) = block["obstacles"]
    assert obstacle["clearance_m"] == 0.04 and obstacle["min_distance_m"] >= 0.04
    assert 0.0 <= obstacle["t_s"] <= summary["duration_s"]
    # an independent dense look: every row keeps the 4 cm (the verdict also covers between)
    problem = load_problem(parse_scenario(data), n_threads=1)
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    cols = [header.index(f"theta_{i + 1}") for i in range(problem.chaser.n_joints)]
    from ffplan.simulation.replay import replay_joint_path

    kind = problem.chaser.kind
    rep = replay_joint_path(problem.chaser, rows[:, cols], kind.element(problem.start_att),
                            problem.r_cm)
    assert min(problem.scene.min_distance(q) for q in rep.q[::10]) >= 0.04 - 1e-9
    verify = subprocess.run([sys.executable, "-m", "ffplan", "verify", str(out),
                             "--no-forward"], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stdout + verify.stderr
