"""The capture suite (models/scenarios/capture/*.toml, issue 25): every task plans and verifies.

Each task's header states its straight-path gap as ``ffplan info --gap`` computes it; each plans
with ``optimize``, and ``ffplan verify``'s forward simulation (the plan's torques under PD
tracking, the target propagated from the run's scenario) meets the capture at t_c within the
issue's bars: 1 mm, 1 mm/s and, where the attitude is matched, 0.05 °/s; the satellite within
its tolerance and every clearance proven against the moving obstacles.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from ffplan.optimize.gap import straight_path_report
from ffplan.run.plan import plan
from ffplan.run.rundir import write_run
from ffplan.run.verify import verify_run
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import load_problem

CAPTURE = Path(__file__).resolve().parent.parent / "models" / "scenarios" / "capture"
FILES = sorted(CAPTURE.glob("*.toml"))
SPEED = re.compile(r"moves at (?P<mm_s>[0-9]+\.[0-9]+) mm/s")
TURN = re.compile(r"omega turns (?P<deg>[0-9.]+) deg in CS_ine")
GAP = re.compile(r"the goal attitude is (?P<gap>[0-9]+\.[0-9]+) deg from what the straight"
                 r"\s*(?:#\s*)?joint path leaves")


def test_the_capture_suite_has_what_the_issue_asks() -> None:
    names = {p.stem for p in FILES}
    assert {"planar_spin_2", "planar_spin_5", "ur5_spin_3", "panda_spin_3",
            "ur5_tumble"} <= names
    tumble = load_scenario(CAPTURE / "ur5_tumble.toml").target
    assert tumble is not None and tumble.inertia_kgm2 is not None
    motion = tumble.motion()
    (_, w0), (_, w1) = motion.twist(0.0), motion.twist(20.0)
    # a non-principal spin: the angular velocity turns in CS_ine (it precesses)
    assert float(abs(w0[0] @ w1[0]) / (abs(w0[0] @ w0[0]))) < 0.99


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_the_header_states_the_gap(path: Path) -> None:
    text = " ".join(line.lstrip("# ") for line in path.read_text().splitlines()
                    if line.startswith("#"))
    found = GAP.search(text)
    assert found, f"{path.name}: no 'How hard' gap in the header"
    problem = load_problem(load_scenario(path), n_threads=1)
    report = straight_path_report(problem)
    assert float(found["gap"]) == pytest.approx(report["straight_path_gap_deg"], abs=0.006)
    # the grasp frame's speed at t_c, and a tumble's turn of ω in CS_ine, as the header says
    capture = problem.capture
    assert capture is not None
    (v,), (w,) = capture.grasp.twist(capture.t_c)
    speed = SPEED.search(text)
    assert speed, f"{path.name}: no grasp speed in the header"
    assert float(speed["mm_s"]) == pytest.approx(1e3 * float(np.linalg.norm(v)), abs=0.006)
    turn = TURN.search(text)
    if capture.motion.inertia is not None:
        assert turn, f"{path.name}: a tumble's header says how far ω turns"
        (_, w0), (_, w1) = capture.motion.twist(0.0), capture.motion.twist(capture.t_c)
        angle = np.degrees(np.arccos(np.clip(w0[0] @ w1[0] / np.linalg.norm(w0[0])
                                             / np.linalg.norm(w1[0]), -1.0, 1.0)))
        assert float(turn["deg"]) == pytest.approx(angle, abs=0.5)


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_every_capture_task_plans_and_verifies(path: Path, tmp_path: Path) -> None:
    outcome = plan(load_scenario(path), n_threads=1)
    summary = outcome.summary
    assert summary.success, summary.reason
    v = verify_run(write_run(outcome, tmp_path / "run"), forward=True)
    r = v.report
    assert v.ok and r["collision_free"]
    assert r["capture_relative_position_m"] <= 1e-3
    assert r["capture_relative_velocity_m_s"] <= 1e-3
    capture = outcome.problem.capture
    assert capture is not None
    if capture.match_attitude:
        assert r["capture_relative_angular_velocity_deg_s"] <= 0.05
    assert r["forward_base_attitude_error_deg"] <= outcome.problem.scenario.tol_attitude_deg
    if any(ob.on_target for ob in outcome.problem.scenario.obstacles):
        assert r["min_distance_moving_obstacles_m"] > 0.0
