"""results.csv, report.md (Tables III–V), Figs 14–15 and the OMPL log from fake summaries."""

from __future__ import annotations

import base64
import csv
import json
import math
import re
import sqlite3
from pathlib import Path
from urllib.parse import quote, unquote

import pytest

from ffplan.campaign.report import write_reports
from ffplan.campaign.spec import load_campaign
from ffplan.campaign.store import CampaignStore
from ffplan.run.owned import write_marker

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"


def _summary(planner: str, seed: int, n_ver: int, scale: float, corrected: bool) -> dict:
    k = seed + n_ver / 100 + scale
    ee_err = 0.001 * k
    return {
        "success": planner == "birrt",
        "reason": "" if planner == "birrt" else "base attitude error exceeds the tolerance",
        "planner": planner,
        "seed": seed,
        "n_vertices": n_ver,
        "d_ab": None if planner == "apf" else 0.002 * k,
        "n_ab": 0 if planner == "apf" else int(10 * k),
        "planning_time_s": 1.0 + k,
        "total_time_s": 2.0 + k,
        "final_end_effector": [1.2 + ee_err, -0.1],
        "final_base_attitude": [math.radians(20.0 - 0.1 * k)],
        "final_end_effector_error_m": ee_err,
        "final_base_attitude_error_deg": 0.1 * k,
        "uncorrected_end_effector_error_m": ee_err * (3.0 if corrected else 1.0),
        "uncorrected_base_attitude_error_deg": 0.1 * k * (3.0 if corrected else 1.0),
        "max_abs_torque_nm": 5.0,
        "duration_s": 10.0,
        "collision_free": True,
        "within_joint_limits": True,
        "model_urdf": "/x.urdf",
        "joint_names": ["joint_1", "joint_2"],
        "end_effector_frame": "end_effector",
        "base": "planar",
        "tree_sizes": [n_ver, n_ver] if planner == "birrt" else [n_ver],
        "timings_s": {"dynamics": 0.5, "collision": 0.2, "nearest_neighbours": 0.1,
                      "tree_growth": 1.0 + k},
        "exact_arrival": _arrival(ee_err, 0.1 * k) if corrected else {"enabled": False},
        "versions": {"python": "3.11.7", "ffplan": "0.1.0", "pin": "4.1.0", "coal": "3.0.3",
                     "numpy": "2.4.6", "scipy": "1.17.1"},
        "goal_end_effector": [1.2, -0.1],
        "goal_base_attitude": [0.349],
        "goal_joints": [0.1366, -1.5205],
        "start_joints": [0.982, -2.608],
        "system_com": [0.0, 0.0, 0.0],
        "t_connect_s": None,
        "straight_path_gap_deg": 9.6,
        "steering": {"enabled": False},
    }


def _arrival(ee_err: float, att_err: float) -> dict:
    """A converged exact arrival's block."""
    return {"enabled": True, "converged": True, "reason": "", "iterations": 4, "rounds": 1,
            "time_s": 0.3, "uncorrected_end_effector_error_m": 3.0 * ee_err,
            "uncorrected_base_attitude_error_deg": 3.0 * att_err, "max_correction_rad": 0.01,
            "n_bumps": 4, "active_bumps": 8, "frozen_until_s": 0.0}


@pytest.fixture()
def campaign(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(f'scenario = "{PAPER}"\nplanners = ["birrt", "rrt", "apf"]\nseeds = 2\n'
                    "[grid]\nn_vertices = [100, 200]\nbase_mass_scale = [0.5, 1.0]\n")
    spec = load_campaign(path)
    store = CampaignStore(tmp_path / "out")
    store.prepare(spec)
    for run in spec.runs[:-1]:  # the last run is "not finished yet"
        s = _summary(run.planner, run.seed, run.grid["n_vertices"],
                     run.grid["base_mass_scale"], run.planner == "birrt")
        store.install(run.run_id, {"summary.json": json.dumps(s).encode()})
    store.record_error(spec.runs[-1].run_id, "RuntimeError: boom\ntraceback")
    return spec, store


def test_results_csv_one_row_per_finished_run(campaign):
    spec, store = campaign
    write_reports(spec, store)
    with open(store.root / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["run_id"] for r in rows] == [r.run_id for r in spec.runs[:-1]]
    first = rows[0]
    assert first["grid.n_vertices"] == "100" and first["grid.base_mass_scale"] == "0.5"
    assert float(first["final_end_effector_x"]) == pytest.approx(1.2 + 0.001 * 2.5)
    assert first["final_base_attitude_1"] != ""
    assert first["joint_names"] == "joint_1;joint_2"
    assert first["timings_s.dynamics"] == "0.5" and first["versions.pin"] == "4.1.0"
    assert first["exact_arrival.converged"] == "True" and first["exact_arrival.n_bumps"] == "4"
    assert first["tree_sizes_2"] == "100"
    apf = next(r for r in rows if r["planner"] == "apf")
    assert apf["d_ab"] == "" and apf["tree_sizes_2"] == ""


def test_report_tables_and_figures(campaign):
    spec, store = campaign
    written = write_reports(spec, store)
    report = (store.root / "report.md").read_text()
    assert "## Table III" in report and "## Table IV" in report and "## Table V" in report
    header = next(line for line in report.splitlines() if line.startswith("| Parameter |"))
    assert "Bi-directional RRT" in header and "Basic RRT" in header and "APF" in header
    # corrected and uncorrected errors side by side
    assert "End-effector position error, uncorrected (m)" in report
    assert "Chaser satellite orientation error, uncorrected (°)" in report
    # Table IV: bi-RRT, n_vertices = 100 has seeds 1, 2 × scales 0.5, 1.0 → k = 2.5 … 4.0
    table4 = report.split("## Table IV")[1].split("## ")[0]
    d_min = next(line for line in table4.splitlines() if "closest distance" in line)
    cells = [c.strip() for c in d_min.strip("|").split("|")]
    assert cells[2] == f"{0.002 * 2.5:.4f}" and cells[3] == f"{0.002 * 3.5:.4f}"
    n_max = next(line for line in table4.splitlines() if "(n_AB)" in line)
    assert "Min" in n_max and f"{int(10 * 2.5)}" in n_max
    table5 = report.split("## Table V")[1].split("## ")[0]
    assert "Reduced mass and inertia" in table5 and "Nominal mass and inertia" in table5
    assert "1 failed" in report and "boom" in report
    figs = [p for p in written if p.suffix == ".png"]
    assert [p.name for p in figs] == ["planners.png", "fig14.png", "fig15.png"]
    for p in figs:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "![fig14](figures/fig14.png)" in report
    # the grid varies the satellite, but these fake runs have no trajectories to draw
    assert "Figs. 16–18 skipped" in report and "trajectory.csv" in report
    planners = report.split("## Planners")[1].split("## ")[0]
    rows = [line for line in planners.splitlines() if line.startswith("| birrt")
            or line.startswith("| rrt") or line.startswith("| apf")]
    assert len(rows) == 3 * 4  # planner × (n_vertices × base_mass_scale)
    assert all(" 100 % " in r for r in rows if r.startswith("| birrt"))
    assert all(" 0 % " in r for r in rows if not r.startswith("| birrt"))


def test_report_html_is_self_contained(campaign):
    spec, store = campaign
    write_reports(spec, store)
    page = (store.root / "report.html").read_text()
    assert page.startswith("<!DOCTYPE html>")
    for title in ("Table III", "Table IV", "Table V", "Planners", "Figs 14–15", "All runs"):
        assert f">{title}" in page
    assert page.count("<table>") == 5
    images = re.findall(r'<img src="([^"]+)"', page)
    assert len(images) == 3  # planners, Figs 14 and 15
    for src in images:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert not re.search(r'(src|href)="(https?:)?//', page)  # nothing from a network
    assert "<script" not in page and "<link" not in page
    links = set(re.findall(r'<a href="(runs/[^"]+)"', page))
    finished = [r.run_id for r in spec.runs[:-1]]
    assert links == {f"runs/{quote(rid)}/" for rid in finished}  # no replays yet
    assert all((store.root / unquote(h)).is_dir() for h in links)
    assert "RuntimeError: boom" in page  # the failed run


def test_ompl_log_parses_with_ompls_converter(campaign, tmp_path):
    stats = pytest.importorskip("ompl._benchmark_statistics")
    spec, store = campaign
    log = tmp_path / "c.log"
    write_reports(spec, store, ompl_log=log)
    db = tmp_path / "c.db"
    stats.readBenchmarkLog(str(db), [str(log)], False)
    con = sqlite3.connect(db)
    names = [n for (n,) in con.execute("SELECT name FROM plannerConfigs")]
    assert "ffplan_birrt_n_vertices_100_base_mass_scale_0_5" in names
    assert len(names) == 3 * 4
    n_runs = con.execute("SELECT count(*) FROM runs").fetchone()[0]
    assert n_runs == len(spec.runs) - 1
    solved = con.execute("SELECT sum(solved) FROM runs").fetchone()[0]
    assert solved == 8
    d_ab = con.execute("SELECT d_AB FROM runs WHERE d_AB IS NULL").fetchall()
    assert len(d_ab) == 2 * 4 - 1  # apf: null d_AB


def test_stale_temporaries_are_removed_and_changed_scenarios_refused(campaign, tmp_path):
    spec, store = campaign
    stale = store.runs_dir / ".ffplan-run-4206549-birrt-seed001-abc"  # pid above pid_max: gone
    stale.mkdir()
    write_marker(stale)
    store.prepare(spec)
    assert not stale.exists()
    other = tmp_path / "c2.toml"
    other.write_text(f'scenario = "{PAPER}"\nplanners = ["birrt", "rrt", "apf"]\nseeds = 2\n'
                     "[overrides]\nk_bi = 3\n"
                     "[grid]\nn_vertices = [100, 200]\nbase_mass_scale = [0.5, 1.0]\n")
    from ffplan.errors import ScenarioError

    with pytest.raises(ScenarioError, match="different scenario"):
        store.prepare(load_campaign(other))


def test_figs_16_18_take_one_bi_rrt_run_per_mass_first_seed_and_grid_values(campaign):
    from ffplan.campaign.report_figures import mass_case_records, mass_keys
    from ffplan.campaign.results import collect

    spec, store = campaign
    assert mass_keys(spec) == ["base_mass_scale"]
    records = collect(spec, store)
    picked = [r.spec.run_id for r in mass_case_records(spec, records)]
    assert picked == ["birrt-seed001-n_vertices=100-base_mass_scale=0.5",
                      "birrt-seed001-n_vertices=100-base_mass_scale=1"]
    # without the first seed's run of a case, that case takes its first finished run
    later = [r for r in records if r.spec.run_id != picked[1]]
    assert [r.spec.run_id for r in mass_case_records(spec, later)] == [
        picked[0], "birrt-seed001-n_vertices=200-base_mass_scale=1"]
    assert mass_case_records(spec, [r for r in records if r.spec.planner != "birrt"]) == []


def test_figs_16_18_only_when_the_grid_varies_the_satellite(tmp_path):
    from ffplan.campaign.report_figures import mass_keys

    varied = tmp_path / "m.toml"
    varied.write_text(f'scenario = "{PAPER}"\n[grid]\nn_vertices = [100]\n'
                      '"robot.base_mass" = [30.0, 60.0]\n')
    assert mass_keys(load_campaign(varied)) == ["robot.base_mass"]
    plain = tmp_path / "p.toml"
    plain.write_text(f'scenario = "{PAPER}"\n[grid]\nn_vertices = [100, 200]\n')
    spec = load_campaign(plain)
    assert mass_keys(spec) == []
    store = CampaignStore(tmp_path / "out")
    store.prepare(spec)  # no run finished yet: the reports are still written
    write_reports(spec, store)
    assert "Figs 16–18" not in (store.root / "report.md").read_text()
    page = (store.root / "report.html").read_text()
    assert "Figs 16–18" not in page and "0 of 2 runs finished" in page
