"""End to end: the optimize planner and the tree planners' steering arrival stage."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from tests.optimize.conftest import SCENARIOS, with_gap

from ffplan.cli import main
from ffplan.run.plan import plan
from ffplan.run.rundir import write_run
from ffplan.run.summary import RunSummary
from ffplan.run.verify import verify_run
from ffplan.scenario import load_scenario

MODELS = SCENARIOS.parent


def _assert_exact(summary):
    assert summary.success, summary.reason
    assert summary.final_base_attitude_error_deg < 1e-6
    assert summary.final_end_effector_error_m < 1e-6
    assert summary.collision_free and summary.within_joint_limits


@pytest.mark.slow
def test_optimize_reaches_a_3d_goal_attitude_and_verifies(tmp_path):
    """UR5 capture with its goal attitude 2.5° (about x and z) from the straight path."""
    sc, _ = with_gap("ur5_capture", 2.5, (1.0, 0.0, 1.0), algorithm="optimize")
    out = plan(sc)
    s = out.summary
    assert s.straight_path_gap_deg == pytest.approx(2.5, abs=0.05)
    _assert_exact(s)
    st = s.steering
    assert st is not None and st.success and st.seed == "straight"
    assert st.largest_joint_deviation_rad is not None
    assert st.largest_joint_deviation_rad > 0.05  # it did steer
    assert st.min_clearance_m is not None and st.min_clearance_m >= sc.planner.collision.margin_m
    run = write_run(out, tmp_path / "run")
    v = verify_run(run)
    assert v.ok
    assert v.report["replay_base_attitude_error_deg"] < 1e-6
    assert v.report["forward_base_attitude_error_deg"] < 1e-3


@pytest.mark.slow
def test_optimize_goes_around_an_obstacle_the_straight_path_hits():
    """Section 5: the straight joint path cuts through the obstacle (clearance -6.6 cm)."""
    sc = load_scenario(SCENARIOS / "paper_planar.toml").with_overrides(algorithm="optimize")
    out = plan(sc)
    s = out.summary
    _assert_exact(s)
    assert s.steering is not None and s.steering.seed is not None
    assert s.steering.seed.startswith("rrt-connect")
    # every output sample keeps the planning clearance, not only the optimiser's samples
    scene = out.problem.scene
    assert not np.any(scene.collides(out.replay.q, with_margin=True))


def _tight_planar_urdf(tmp_path: Path, lo: list[float], hi: list[float]) -> Path:
    text = (MODELS / "paper_planar_2dof.urdf").read_text()
    limits = iter(zip(lo, hi, strict=True))

    def repl(m: re.Match[str]) -> str:
        a, b = next(limits)
        return f'<limit lower="{a}" upper="{b}"'

    text = re.sub(r'<limit lower="[^"]+" upper="[^"]+"', repl, text)
    path = tmp_path / "tight_planar.urdf"
    path.write_text(text)
    return path


@pytest.mark.slow
def test_an_impossible_reorientation_under_tight_limits_exits_1_naming_them(tmp_path, capsys):
    """Joints boxed in around the straight path cannot turn the base by 60° more."""
    start, goal = [0.982, -2.608], [0.1366, -1.5205]
    lo = [min(a, b) - 0.05 for a, b in zip(start, goal, strict=True)]
    hi = [max(a, b) + 0.05 for a, b in zip(start, goal, strict=True)]
    urdf = _tight_planar_urdf(tmp_path, lo, hi)
    scen = tmp_path / "impossible.toml"
    scen.write_text(f'''
[robot]
urdf = "{urdf}"
base = "planar"
end_effector = "end_effector"
[start]
joints = {start}
base_attitude = [0.0]
[goal]
joints = {goal}
base_attitude = [1.3]
[planner]
algorithm = "optimize"
n_vertices = 300
''')  # small bi-RRT seed trees: the limits hold back every seed whatever its trees
    rc = main(["plan", str(scen), "-o", str(tmp_path / "run"), "--quiet"])
    assert rc == 1
    s = RunSummary.from_json(json.loads((tmp_path / "run" / "summary.json").read_text()))
    assert not s.success
    assert "held back by the joint limits of" in s.reason
    assert "° of the attitude goal" in s.reason
    assert "seed tried" in s.reason or "seeds tried" in s.reason
    assert "needs" not in s.reason  # one attempt's limiter, not a claim about the task
    assert s.steering is not None and s.steering.best_attitude_residual_deg is not None
    assert s.steering.best_attitude_residual_deg > 1.0


@pytest.mark.slow
def test_birrt_steers_what_its_trees_leave_through_the_arrival_stage():
    """A 3D task with a 2° gap, small trees: the bi-RRT plus its arrival stage succeeds."""
    sc, _ = with_gap("ur5_capture", 2.0, (0.0, 1.0, 1.0), algorithm="birrt", n_vertices=300)
    out = plan(sc)
    s = out.summary
    _assert_exact(s)
    arrived = (s.exact_arrival is not None and s.exact_arrival.converged) or (
        s.steering is not None and s.steering.success)
    assert arrived


def test_the_plan_line_of_optimize_names_its_seed_and_gap(tmp_path, capsys):
    """`ffplan plan --planner optimize` reports the seed used and the straight-path gap."""
    scenario = SCENARIOS / "suite" / "planar_turn_40.toml"
    code = main(["plan", str(scenario), "--planner", "optimize", "-o", str(tmp_path / "r")])
    out = capsys.readouterr().out
    assert code == 0, out
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert f"seed={summary['steering']['seed']} " in out
    assert f"gap={summary['straight_path_gap_deg']:.3g} deg" in out
    assert "d_AB" not in out
