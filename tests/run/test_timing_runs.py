"""Plans at the time-optimal timing: shorter than the uniform one, the same arrival, verified.

Each case plans once and times the same path both ways (``finish``); the time-optimal run is
written and checked by ``verify`` (the replay of its rows, and the PD-tracked simulation of its
torques within the scenario's tolerances). Bad ``[trajectory] timing`` and ``[limits]`` values
are exit 2 naming the key.
"""

from __future__ import annotations

import dataclasses
import json
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from ffplan.cli import main
from ffplan.run.plan import PlanOutcome, finish
from ffplan.run.planners import run_planner
from ffplan.run.rundir import write_run
from ffplan.run.verify import verify_run
from ffplan.scenario import load_scenario, parse_scenario
from ffplan.scenario.model import scenario_toml
from ffplan.scenario.problem import load_problem

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"
UR5 = ROOT / "models" / "scenarios" / "ur5_capture.toml"


def both_timings(path: Path, **planner: object) -> tuple[PlanOutcome, PlanOutcome]:
    """(uniform, time-optimal) outcomes of one planned path."""
    sc = load_scenario(path).with_overrides(**planner)
    problem = load_problem(sc, n_threads=1)
    planned = run_planner(problem, None)
    uniform = finish(problem, planned, time.perf_counter())
    optimal_sc = dataclasses.replace(sc, timing="time-optimal", duration_s=None)
    optimal = finish(dataclasses.replace(problem, scenario=optimal_sc), planned,
                     time.perf_counter())
    return uniform, optimal


def check_time_optimal(uniform: PlanOutcome, optimal: PlanOutcome, tmp_path: Path) -> None:
    u, o = uniform.summary, optimal.summary
    timing = o.timing
    assert timing is not None and timing.method == "time-optimal"
    assert o.success == u.success, o.reason
    assert o.duration_s < u.duration_s
    torque, rate = timing.max_torque_ratio, timing.max_joint_velocity_ratio
    assert torque is not None and rate is not None
    assert torque <= 1.0 + 1e-9 and rate <= 1.0 + 1e-9
    assert max(torque, rate) > 0.999
    # zero momentum: the retimed rows arrive where the uniform ones do
    assert np.allclose(o.final_base_attitude, u.final_base_attitude, rtol=0, atol=1e-9)
    assert np.allclose(o.final_end_effector, u.final_end_effector, rtol=0, atol=1e-9)
    out = tmp_path / "optimal"
    write_run(optimal, out)
    written = json.loads((out / "summary.json").read_text())
    assert written["timing"]["method"] == "time-optimal"
    v = verify_run(out)
    sc = optimal.problem.scenario
    assert v.ok == u.success and v.report["within_timing_limits"]  # apf misses the attitude
    assert v.report["max_torque_ratio"] == torque
    assert v.report["replay_base_attitude_error_deg"] == pytest.approx(
        u.final_base_attitude_error_deg, abs=1e-9)
    # the PD-tracked simulation of the torques arrives where the rows do, within tolerance
    assert abs(v.report["forward_end_effector_error_m"]
               - v.report["replay_end_effector_error_m"]) <= sc.tol_end_effector_m
    assert abs(v.report["forward_base_attitude_error_deg"]
               - v.report["replay_base_attitude_error_deg"]) <= sc.tol_attitude_deg
    t = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)[:, 0]
    assert t[-1] == pytest.approx(o.duration_s) and np.all(np.diff(t) > 0)


@pytest.mark.slow
@pytest.mark.parametrize("planner", [{"algorithm": "optimize"}, {"algorithm": "apf"},
                                     {"algorithm": "rrt", "n_vertices": 300}])
def test_planar_time_optimal(planner: dict[str, object], tmp_path: Path) -> None:
    check_time_optimal(*both_timings(PAPER, **planner), tmp_path)


@pytest.mark.slow
def test_3d_time_optimal_birrt(tmp_path: Path) -> None:
    """The UR5 capture by bi-RRT with exact arrival (its 30 s duration dropped)."""
    check_time_optimal(*both_timings(UR5, n_vertices=400), tmp_path)


def test_timing_keys_read_back_from_the_scenario_as_run() -> None:
    text = SMALL + ('\n[trajectory]\ntiming = "time-optimal"\n'
                    '[limits]\njoint_velocity = [2.0, 3.0]\n')
    sc = parse_scenario(tomllib.loads(text), PAPER)
    table = scenario_toml(sc)
    assert table["trajectory"]["timing"] == "time-optimal"
    again = parse_scenario(table, PAPER)
    assert again.timing == "time-optimal" and again.duration_s is None
    assert np.array_equal(again.joint_velocity_limits, [2.0, 3.0])
    assert scenario_toml(load_scenario(PAPER))["trajectory"]["timing"] == "uniform"


def _plan_exit(tmp_path: Path, text: str, capsys: pytest.CaptureFixture[str]
               ) -> tuple[int, str]:
    scenario = tmp_path / "s.toml"
    scenario.write_text(text)
    code = main(["plan", str(scenario), "-o", str(tmp_path / "out"), "--quiet"])
    return code, capsys.readouterr().err


SMALL = PAPER.read_text().replace("n_vertices = 50000", "n_vertices = 50")


@pytest.mark.parametrize("extra,key", [
    ('[trajectory]\ntiming = "fast"\n', "[trajectory] timing: unknown timing 'fast'"),
    ("[trajectory]\ntiming = 3\n", "[trajectory] timing: expected a string"),
    ("[limits]\njoint_velocity = [1.0, -1.0]\n", "[limits] joint_velocity: limits must be > 0"),
    ("[limits]\njoint_velocity = [1.0]\n", "[limits] joint_velocity: expected 2 values"),
    ('[trajectory]\ntiming = "time-optimal"\nduration = 5.0\n', "[trajectory] duration: the "
     "time-optimal timing"),
])
def test_bad_timing_values_exit_2(extra: str, key: str, tmp_path: Path,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    code, err = _plan_exit(tmp_path, SMALL + "\n" + extra, capsys)
    assert code == 2 and key in err, err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_time_optimal_needs_every_torque_limit(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    urdf = (ROOT / "models" / "paper_planar_2dof.urdf").read_text()
    assert urdf.count('effort="100"') == 2
    (tmp_path / "arm.urdf").write_text(urdf.replace('effort="100"', 'effort="0"', 1))
    text = SMALL.replace('model = "paper_planar_2dof"', 'urdf = "arm.urdf"')
    code, err = _plan_exit(tmp_path, text + '\n[trajectory]\ntiming = "time-optimal"\n', capsys)
    assert code == 2 and "[limits] torque: the time-optimal timing needs a torque limit" in err
    assert "joint_1" in err and not (tmp_path / "out").exists()
