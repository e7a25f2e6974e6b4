"""``ffplan campaign`` end to end: the baselines on the paper scenario, Ctrl-C and resume, Dask."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ffplan.cli import main

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"
KEYS = ("success", "reason", "planner", "seed", "n_vertices", "d_ab", "n_ab", "planning_time_s",
        "total_time_s", "final_end_effector", "final_base_attitude",
        "final_end_effector_error_m", "final_base_attitude_error_deg", "max_abs_torque_nm",
        "duration_s", "collision_free", "within_joint_limits", "model_urdf", "joint_names",
        "end_effector_frame", "versions")


def _campaign(tmp_path: Path, planners: str, seeds: str, n_vertices: int) -> Path:
    path = tmp_path / "small.toml"
    path.write_text(f'name = "small"\nscenario = "{PAPER}"\nplanners = {planners}\n'
                    f"seeds = {seeds}\n[overrides]\nn_vertices = {n_vertices}\n")
    return path


def _finished(runs: Path) -> list[str]:
    if not runs.is_dir():
        return []
    return sorted(p.name for p in runs.iterdir()
                  if not p.name.startswith(".") and (p / "summary.json").is_file())


def _check_run_dir(run: Path, planner: str) -> dict:
    from ffplan.run.rundir import read_run
    from ffplan.scenario import load_scenario

    record, header, rows = read_run(run)
    summary = record.to_json()
    for key in KEYS:
        assert key in summary
    assert summary["planner"] == planner
    assert header[:3] == ["t", "theta_1", "theta_2"] and header[-2:] == ["ee_x", "ee_y"]
    assert np.allclose(rows[0, 1:3], [0.982, -2.608])
    assert summary["within_joint_limits"]
    # the verdict is continuous and holds the default 5 mm clearance: a baseline (rrt) path
    # that skims it is written, but as a failure that says why
    assert summary["collision_free"] == summary["clearance"]["proven"]
    if not summary["collision_free"]:
        assert not summary["success"] and "does not keep its clearances" in summary["reason"]
    assert load_scenario(run / "scenario.toml").planner.algorithm == planner
    trees = np.load(run / "trees.npz")
    assert trees["a_states"].shape[0] == summary["tree_sizes"][0]
    return summary


@pytest.mark.slow
@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130),
                                              (signal.SIGTERM, 128 + signal.SIGTERM)])
def test_killed_midway_and_resumed_gives_one_result_per_run(tmp_path, signum, code):
    # six runs one after another: after the first lands, at least five are still to go
    campaign = _campaign(tmp_path, '["rrt", "apf"]', "[1, 2, 3]", 400)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "ffplan", "campaign", str(campaign), "-o", str(out)]
    # a background job of a non-interactive shell inherits SIGINT ignored (POSIX); give the
    # campaign the default disposition so Ctrl-C reaches it as it would from a terminal
    proc = subprocess.Popen([*cmd, "--workers", "1"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while not _finished(out / "runs") and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signum)  # Ctrl-C (or a kill) while the second run is in flight
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "interrupted" in err and "run again to resume" in err and "Traceback" not in err
    first = _finished(out / "runs")
    assert 1 <= len(first) < 6, (first, err)
    kept = {rid: (out / "runs" / rid / "summary.json").stat().st_mtime_ns for rid in first}

    res = subprocess.run([*cmd, "--workers", "2", "--quiet"], capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr
    runs = _finished(out / "runs")
    assert runs == sorted(f"{p}-seed00{s}" for p in ("rrt", "apf") for s in (1, 2, 3))
    assert [p.name for p in (out / "runs").iterdir() if p.name.startswith(".")] == []
    for rid, mtime in kept.items():  # finished runs are never redone
        assert (out / "runs" / rid / "summary.json").stat().st_mtime_ns == mtime
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert sorted(r["run_id"] for r in rows) == runs
    report = (out / "report.md").read_text()
    assert "## Table III" in report and "APF" in report and "Basic RRT" in report

    for rid in runs:
        planner = rid.split("-")[0]
        summary = _check_run_dir(out / "runs" / rid, planner)
        if planner == "apf":
            assert summary["d_ab"] is None and summary["n_ab"] == 0
            assert summary["final_end_effector_error_m"] < 0.01  # the field reaches the target
        else:
            assert summary["tree_sizes"] == [400]
    # a third start has nothing left to do
    again = subprocess.run([*cmd], capture_output=True, text=True, timeout=120)
    assert again.returncode == 0 and "6 earlier, 0 now" in again.stdout


@pytest.mark.slow
def test_dask_local_cluster_runs_match_a_local_plan(tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    campaign = _campaign(tmp_path, '["rrt"]', "[3]", 300)
    out = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        code = main(["campaign", str(campaign), "-o", str(out), "--scheduler",
                     cluster.scheduler_address, "--ompl-log", str(tmp_path / "small.log")])
    assert code == 0, capsys.readouterr().err
    run = out / "runs" / "rrt-seed003"
    summary = _check_run_dir(run, "rrt")
    assert summary["seed"] == 3
    assert (tmp_path / "small.log").read_text().startswith("ffplan version")

    from ffplan.run.plan import plan
    from ffplan.run.rundir import write_run
    from ffplan.scenario import load_scenario

    local = plan(load_scenario(PAPER).with_overrides(algorithm="rrt", seed=3, n_vertices=300),
                 n_threads=1)
    write_run(local, tmp_path / "local")
    assert (tmp_path / "local" / "trajectory.csv").read_bytes() == (
        run / "trajectory.csv").read_bytes()
    assert json.loads((run / "summary.json").read_text())["d_ab"] == local.summary.d_ab


def test_unreachable_scheduler_is_bad_input_and_writes_nothing(tmp_path):
    pytest.importorskip("distributed")
    from ffplan.campaign import run_campaign
    from ffplan.errors import ScenarioError

    campaign = _campaign(tmp_path, '["rrt"]', "[1]", 10)
    with pytest.raises(ScenarioError, match="cannot reach the Dask scheduler"):
        run_campaign(campaign, tmp_path / "o", scheduler="tcp://127.0.0.1:9",
                     connect_timeout_s=1.0)
    assert not (tmp_path / "o").exists()


def _without_clock(value):
    """A summary without its wall-clock fields (``*time_s``, ``*times_s``, ``timings_s``)."""
    if not isinstance(value, dict):
        return value
    return {k: _without_clock(v) for k, v in value.items()
            if not k.endswith(("time_s", "times_s", "timings_s"))}


@pytest.mark.slow
def test_a_campaigns_runs_do_not_depend_on_its_worker_count(tmp_path):
    from ffplan.campaign import run_campaign

    campaign = _campaign(tmp_path, '["rrt", "birrt"]', "[1]", 300)
    # the trees and the paper's plan from them (the arrival stage is tested on its own)
    campaign.write_text(campaign.read_text() + "exact_arrival = false\n")
    outs = {n: tmp_path / f"workers{n}" for n in (1, 2)}
    for n, out in outs.items():
        assert run_campaign(campaign, out, workers=n, progress=False).completed == 2
    runs = _finished(outs[1] / "runs")
    assert runs == _finished(outs[2] / "runs") == ["birrt-seed001", "rrt-seed001"]
    for rid in runs:
        one, two = (outs[n] / "runs" / rid for n in (1, 2))
        assert (one / "trajectory.csv").read_bytes() == (two / "trajectory.csv").read_bytes()
        with np.load(one / "trees.npz") as a, np.load(two / "trees.npz") as b:
            assert sorted(a.files) == sorted(b.files)
            assert all(np.array_equal(a[k], b[k]) for k in a.files)
        s1, s2 = (json.loads((d / "summary.json").read_text()) for d in (one, two))
        assert _without_clock(s1) == _without_clock(s2)
