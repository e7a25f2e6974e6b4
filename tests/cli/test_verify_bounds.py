"""``ffplan verify`` checks up front what it would simulate (issue 20, item 14).

It simulates the torques at 1 ms steps over the whole trajectory: a run of 1e5 s ran past
120 s and 1e7 s ran out of memory. A trajectory past the bound of ``[trajectory] duration``
(600 s) is refused with exit 2 before anything is simulated; ``--no-forward`` still replays it.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

import pytest

from ffplan.cli import main

ROOT = Path(__file__).resolve().parents[2]
PAPER = (ROOT / "models" / "scenarios" / "paper_planar.toml").read_text()


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("verify")
    scenario = tmp / "s.toml"
    scenario.write_text(PAPER.replace("n_vertices = 50000",
                                      "n_vertices = 50\nbatch_size = 8\nexact_arrival = false"))
    assert main(["plan", str(scenario), "-o", str(tmp / "run"), "--quiet"]) in (0, 1)
    return tmp / "run"


def _stretch(run: Path, duration_s: float) -> None:
    """Scale the time column so that the trajectory lasts ``duration_s``."""
    path = run / "trajectory.csv"
    rows = list(csv.reader(path.open()))
    scale = duration_s / float(rows[-1][0])
    for row in rows[1:]:
        row[0] = repr(float(row[0]) * scale)
    with path.open("w", newline="") as f:
        csv.writer(f).writerows(rows)


def test_a_trajectory_past_the_bound_is_refused_before_it_is_simulated(
        run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    run = tmp_path / "long"
    run.mkdir()
    for f in run_dir.iterdir():
        if f.is_file():
            (run / f.name).write_bytes(f.read_bytes())
    _stretch(run, 1e7)
    started = time.perf_counter()
    code = main(["verify", str(run)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "trajectory.csv" in err[0] and "600 s" in err[0]
    assert "--no-forward" in err[0]
    assert time.perf_counter() - started < 60  # 1e7 s at 1 ms would take days
    assert main(["verify", str(run), "--no-forward"]) in (0, 1)  # the replay alone still runs


def test_torque_limits_that_stretch_the_motion_past_the_bound_fail_the_plan(tmp_path: Path):
    """[limits] torque = 1e-300 N·m scaled the motion to 2e151 s, written as a success."""
    import json

    scenario = tmp_path / "s.toml"
    scenario.write_text(PAPER.replace("n_vertices = 50000", "n_vertices = 50\nbatch_size = 8")
                        + "\n[limits]\ntorque = [1e-300, 1e-300]\n")
    assert main(["plan", str(scenario), "-o", str(tmp_path / "run"), "--quiet"]) == 1
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert not summary["success"]
    assert "beyond the 600 s" in summary["reason"]
