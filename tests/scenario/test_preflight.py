"""The checks before planning: the memory a process may really use, what a planner grows.

Issue 20, item 14: preflight compared with MemAvailable only (not ``ulimit -v`` or the
cgroup's limit), the API's ``plan()`` skipped it, ``optimize`` with ``n_vertices = 1e9`` was
refused although it grows at most 3,000 vertices per tree, and 20,000 obstacles ran past
600 s with no estimate.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

import ffplan
from ffplan.errors import ScenarioError
from ffplan.scenario import load_scenario, parse_scenario
from ffplan.scenario import preflight as pf

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"


@pytest.mark.parametrize("proc,group,limit,used,room", [
    ("0::/user.slice/job\n", "user.slice/job", ("memory.max", "1000000000"),
     ("memory.current", "400000000"), 600_000_000),
    ("0::/job\n", "job", ("memory.max", "max"), ("memory.current", "400000000"), None),
    ("5:cpu:/\n4:memory:/job\n0::/\n", "memory/job", ("memory.limit_in_bytes", "2000000000"),
     ("memory.usage_in_bytes", "500000000"), 1_500_000_000),
], ids=["v2", "v2 without a limit", "v1"])
def test_the_cgroup_room_is_its_limit_less_its_use(tmp_path: Path, proc: str, group: str,
                                                   limit: tuple[str, str],
                                                   used: tuple[str, str], room: int | None):
    (tmp_path / "proc").write_text(proc)
    folder = tmp_path / "fs" / group
    folder.mkdir(parents=True)
    for name, text in (limit, used):
        (folder / name).write_text(text + "\n")
    assert pf.cgroup_room(tmp_path / "proc", tmp_path / "fs") == room


def test_a_cgroup_limit_below_the_plan_refuses_it_naming_the_limit(monkeypatch):
    monkeypatch.setattr(pf, "cgroup_room", lambda: 100 * 2**20)
    with pytest.raises(ScenarioError, match=r"\[planner\] n_vertices: .*cgroup's memory limit"):
        pf.preflight(load_scenario(PAPER))


def test_the_address_space_limit_of_the_process_is_honoured(tmp_path: Path):
    """A real ``ulimit -v``: 3 GB above what the process maps, and a plan of about 7.6 GB."""
    scenario = tmp_path / "s.toml"
    scenario.write_text(PAPER.read_text().replace("n_vertices = 50000", "n_vertices = 5000000"))
    code = (
        "import resource, sys\n"
        "from ffplan.cli import main\n"
        "from ffplan.scenario.preflight import _proc_kib\n"
        "room = _proc_kib('/proc/self/status', 'VmSize:') + 3 * 2**30\n"
        "hard = resource.getrlimit(resource.RLIMIT_AS)[1]\n"
        "resource.setrlimit(resource.RLIMIT_AS, (room, hard))\n"
        f"sys.exit(main(['plan', {str(scenario)!r}, '-o', {str(tmp_path / 'out')!r}, "
        "'--quiet']))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert "[planner] n_vertices" in proc.stderr and "ulimit -v" in proc.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("algorithm,refused", [("birrt", True), ("rrt", True),
                                               ("optimize", False), ("apf", False)])
def test_the_estimate_counts_the_vertices_the_chosen_planner_grows(algorithm: str,
                                                                   refused: bool):
    sc = load_scenario(PAPER).with_overrides(algorithm=algorithm, n_vertices=10**9)
    if refused:
        with pytest.raises(ScenarioError, match="n_vertices"):
            pf.preflight(sc)
    else:
        assert pf.preflight(sc).memory_bytes < 2 * 2**30


def test_the_api_plan_runs_the_checks_before_planning():
    sc = load_scenario(PAPER).with_overrides(n_vertices=10**9)
    started = time.perf_counter()
    with pytest.raises(ScenarioError, match=r"\[planner\] n_vertices: the plan would need"):
        ffplan.plan(sc)
    assert time.perf_counter() - started < 60


def test_more_obstacles_than_the_bound_are_refused_when_read():
    box = {"shape": "box", "center": [5.0, 5.0], "size": [0.1, 0.1]}
    data = {"robot": {"model": "paper_planar_2dof"}, "start": {"joints": [0.982, -2.608]},
            "goal": {"joints": [0.1, -1.5], "base_attitude": [0.3]}}
    assert len(parse_scenario({**data, "obstacles": [box] * 1000}).obstacles) == 1000
    with pytest.raises(ScenarioError, match=r"\[\[obstacles\]\]: at most 1000 obstacles, "
                                            r"got 20000"):
        parse_scenario({**data, "obstacles": [box] * 20_000})


def test_the_time_estimate_counts_the_obstacles():
    """Each obstacle is tested against every link at every candidate: 1000 of them cost
    hundreds of times one (the estimate shown with the progress bar said the same for both)."""
    box = {"shape": "box", "center": [5.0, 5.0], "size": [0.1, 0.1]}
    data = {"robot": {"model": "paper_planar_2dof"}, "start": {"joints": [0.982, -2.608]},
            "goal": {"joints": [0.1, -1.5], "base_attitude": [0.3]}}
    one = pf.preflight(parse_scenario({**data, "obstacles": [box]})).growth_s
    many = pf.preflight(parse_scenario({**data, "obstacles": [box] * 1000})).growth_s
    assert many > 100 * one
