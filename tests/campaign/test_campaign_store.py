"""Campaign directories under misuse: a second campaign, corrupt results, killed workers, umask.

Regression tests of issue 13: two campaigns on one DIR ran every plan twice; a summary.json of
``[]`` gave a blank results row and exit 0, a truncated one blocked the campaign for good; every
killed campaign leaked an ``ffplan-<run>-*`` temporary folder; run folders were 0700.
"""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import pytest

from ffplan.campaign import run_campaign
from ffplan.campaign.store import CampaignStore
from ffplan.campaign.worker import remove_stale_folders
from ffplan.cli import main
from ffplan.errors import OutputError

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"


def _campaign(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(f'name = "tiny"\nscenario = "{PAPER}"\nplanners = ["rrt"]\nseeds = [1]\n'
                    "[overrides]\nn_vertices = 60\nbatch_size = 8\n")
    return path


def test_a_second_campaign_on_the_same_directory_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    campaign = _campaign(tmp_path)
    store = CampaignStore(tmp_path / "out")
    with store.lock():
        with pytest.raises(OutputError, match="another campaign"):
            run_campaign(campaign, tmp_path / "out", workers=1, progress=False)
        assert main(["campaign", str(campaign), "-o", str(tmp_path / "out"), "--quiet"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"pid {os.getpid()}" in err[0]
    assert not (tmp_path / "out" / "runs").exists()


@pytest.mark.slow
@pytest.mark.parametrize("content", ["[]", '{"success": true, "d_ab": 0.1', ""])
def test_a_corrupt_summary_is_set_aside_and_planned_again(
        tmp_path: Path, content: str, capsys: pytest.CaptureFixture[str]) -> None:
    campaign = _campaign(tmp_path)
    out = tmp_path / "out"
    assert run_campaign(campaign, out, workers=1, progress=False).completed == 1
    run = out / "runs" / "rrt-seed001"
    (run / "summary.json").write_text(content)
    capsys.readouterr()
    res = run_campaign(campaign, out, workers=1, progress=False)
    err = capsys.readouterr().err
    assert res.completed == 1 and res.skipped == 0 and not res.failed
    assert "rrt-seed001" in err and "planned again" in err
    (aside,) = (out / "corrupt").iterdir()
    assert (aside / "summary.json").read_text() == content
    with open(out / "results.csv") as fh:
        (row,) = list(csv.DictReader(fh))
    assert row["run_id"] == "rrt-seed001" and row["success"] in ("True", "False")


def test_install_honours_the_umask(tmp_path: Path) -> None:
    store = CampaignStore(tmp_path / "out")
    store.runs_dir.mkdir(parents=True)
    previous = os.umask(0o027)
    try:
        run = store.install("r1", {"summary.json": b"{}"})
    finally:
        os.umask(previous)
    assert run.stat().st_mode & 0o777 == 0o750


def test_stale_worker_folders_are_removed(tmp_path: Path) -> None:
    dead = 2**22 + 54321  # above the usual pid_max: no such process
    stale = Path(tempfile.mkdtemp(prefix=f"ffplan-{dead}-rrt-seed001-"))
    (stale / "run").mkdir()
    live = Path(tempfile.mkdtemp(prefix=f"ffplan-{os.getppid()}-rrt-seed002-"))
    try:
        remove_stale_folders()
        assert not stale.exists() and live.is_dir()
    finally:
        for folder in (stale, live):
            shutil.rmtree(folder, ignore_errors=True)


def test_a_terminated_worker_removes_its_folder(tmp_path: Path) -> None:
    marker = tmp_path / "folder.txt"
    script = textwrap.dedent(f"""
        import os, tempfile, time
        from pathlib import Path
        from ffplan.campaign import worker
        worker.init_local_worker(os.getppid())
        tmp = Path(tempfile.mkdtemp(prefix=f"ffplan-{{os.getpid()}}-run-"))
        worker._current_tmp.append(tmp)
        (tmp / "trees.npz").write_bytes(b"x" * 1000)
        Path({str(marker)!r}).write_text(str(tmp))
        time.sleep(60)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script])
    deadline = time.time() + 60
    while not marker.exists() and time.time() < deadline:
        time.sleep(0.05)
    folder = Path(marker.read_text())
    assert folder.is_dir()
    proc.terminate()  # what Pool.terminate() does on Ctrl-C
    proc.wait(timeout=30)
    assert not folder.exists()
