"""Campaign directories under misuse: a second campaign, corrupt results, killed workers, umask.

Regression tests of issue 13: two campaigns on one DIR ran every plan twice; a summary.json of
``[]`` gave a blank results row and exit 0, a truncated one blocked the campaign for good; every
killed campaign leaked an ``ffplan-<run>-*`` temporary folder; run folders were 0700.

Regression tests of issue 20: any campaign deleted ``$TMPDIR/ffplan-<digits>-*`` folders of the
user, a directory with ``runs/`` was taken for a campaign and its report.html overwritten, a
start removed every dot-folder under DIR/runs/, ``DIR/.lock -> victim`` truncated the victim, a
report.html that is a directory ended in exit 3, ``seeds = 100000000`` was accepted.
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
from ffplan.campaign.spec import load_campaign
from ffplan.campaign.store import CampaignStore
from ffplan.campaign.worker import remove_stale_folders
from ffplan.cli import main
from ffplan.errors import OutputError
from ffplan.run.owned import write_marker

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


DEAD = 2**22 + 54321  # above the usual pid_max: no such process


def _marked(path: Path, name: str | None = None) -> Path:
    path.mkdir()
    write_marker(path, name)
    return path


def test_only_marked_stale_worker_folders_are_removed(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    stale = _marked(tmp_path / f"ffplan-{DEAD}-rrt-seed001-x1")
    (stale / "run").mkdir()
    live = _marked(tmp_path / f"ffplan-{os.getppid()}-rrt-seed002-x2")
    notes = tmp_path / "ffplan-20250101-notes"  # issue 20 item 2: the user's, by name alone
    notes.mkdir()
    (notes / "n.txt").write_text("mine")
    copied = _marked(tmp_path / f"ffplan-{DEAD}-copy", f"ffplan-{DEAD}-rrt-seed001-x1")
    remove_stale_folders()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, notes.name,
                                                                 copied.name])
    assert (notes / "n.txt").read_text() == "mine"


def _seeded_campaign_dir(campaign: Path, out: Path) -> None:
    """DIR as an earlier start left it (its campaign record written, no run finished)."""
    CampaignStore(out).prepare(load_campaign(campaign))


@pytest.mark.slow
def test_a_campaign_keeps_the_users_tmp_folders_and_dot_folders_under_runs(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Issue 20 items 2 and 4, as a user meets them: ``mkdir /tmp/ffplan-20250101-notes``."""
    tmpdir = tmp_path / "tmp"
    notes = tmpdir / "ffplan-20250101-notes"
    notes.mkdir(parents=True)
    monkeypatch.setenv("TMPDIR", str(tmpdir))  # the spawned workers' temporary directory
    campaign, out = _campaign(tmp_path), tmp_path / "out"
    _seeded_campaign_dir(campaign, out)
    mine = out / "runs" / ".my_notes"
    mine.mkdir()
    (mine / "n.txt").write_text("mine")
    assert main(["campaign", str(campaign), "-o", str(out), "--quiet", "--workers", "1"]) in (0, 1)
    assert (out / "runs" / "rrt-seed001" / "summary.json").is_file()
    assert (mine / "n.txt").read_text() == "mine" and notes.is_dir()
    assert sorted(os.listdir(tmpdir)) == [notes.name]  # the worker's own folder is gone
    assert ".ffplan-tmp" not in os.listdir(out / "runs" / "rrt-seed001")


def test_a_start_removes_only_marked_stale_temporaries_under_runs(tmp_path: Path) -> None:
    campaign, out = _campaign(tmp_path), tmp_path / "out"
    _seeded_campaign_dir(campaign, out)
    runs = out / "runs"
    stale = _marked(runs / f".ffplan-run-{DEAD}-rrt-seed001-x1")
    kept = [runs / ".my_notes", runs / ".rrt-seed001.abc"]
    for folder in kept:
        folder.mkdir()
    kept.append(_marked(runs / f".ffplan-run-{DEAD}-copy", stale.name))
    CampaignStore(out).prepare(load_campaign(campaign))
    assert not stale.exists() and all(folder.is_dir() for folder in kept)


def _one_line_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str], *names: str) -> str:
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert all(name in err[0] for name in names), err[0]
    return err[0]


def test_a_folder_with_runs_and_a_users_report_is_not_a_campaign(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 20 item 3: ``ffplan plan s.toml; echo mine > report.html; ffplan campaign c -o .``."""
    work = tmp_path / "work"
    (work / "runs" / "paper_planar-20250101-120000").mkdir(parents=True)
    (work / "report.html").write_text("mine")
    monkeypatch.chdir(work)
    campaign = _campaign(tmp_path)
    _one_line_exit_2(["campaign", str(campaign), "-o", ".", "--quiet"], capsys,
                     "not an ffplan campaign directory")
    assert sorted(os.listdir(work)) == ["report.html", "runs"]  # not even a .lock
    assert (work / "report.html").read_text() == "mine"
    assert os.listdir(work / "runs") == ["paper_planar-20250101-120000"]


def test_a_campaign_record_that_is_not_ffplans_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "campaign.json").write_text('{"mine": true}')
    with pytest.raises(OutputError, match="not an ffplan campaign directory"):
        CampaignStore(out).prepare(load_campaign(_campaign(tmp_path)))
    assert os.listdir(out) == ["campaign.json"]


@pytest.mark.parametrize("entry", [".lock", "report.html", "results.csv", "figures", "runs"])
def test_no_write_through_a_link_in_the_campaign_directory(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], entry: str) -> None:
    """Issue 20 item 5: ``DIR/.lock -> victim`` was truncated to a pid."""
    campaign, out = _campaign(tmp_path), tmp_path / "out"
    _seeded_campaign_dir(campaign, out)
    victim = tmp_path / "victim"
    if entry in ("figures", "runs"):
        victim.mkdir()
        shutil.rmtree(out / entry, ignore_errors=True)
    else:
        victim.write_text("precious")
    (out / entry).symlink_to(victim)
    _one_line_exit_2(["campaign", str(campaign), "-o", str(out), "--quiet"], capsys,
                     str(out / entry), "symbolic link")
    assert (os.listdir(victim) == [] if victim.is_dir() else victim.read_text() == "precious")


def test_a_report_that_is_a_directory_is_refused_before_planning(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 20 item 13: a campaign whose report.html is a directory ended in exit 3."""
    campaign, out = _campaign(tmp_path), tmp_path / "out"
    _seeded_campaign_dir(campaign, out)
    (out / "report.html").mkdir()
    _one_line_exit_2(["campaign", str(campaign), "-o", str(out), "--quiet"], capsys,
                     str(out / "report.html"), "not a regular file")
    assert os.listdir(out / "runs") == [] and (out / "report.html").is_dir()


def test_a_report_file_turned_into_a_link_is_not_written_through(tmp_path: Path) -> None:
    store = CampaignStore(tmp_path / "out")
    store.root.mkdir()
    victim = tmp_path / "victim"
    victim.write_text("precious")
    (store.root / "report.md").symlink_to(victim)
    (store.root / ".report.md.tmp").symlink_to(victim)  # the old fixed temporary name
    with pytest.raises(OutputError, match="symbolic link"):
        store.write_text("report.md", "# report\n")
    store.write_text("report.html", "<html></html>")
    assert victim.read_text() == "precious"
    assert (store.root / "report.html").read_text() == "<html></html>"
    assert sorted(os.listdir(store.root)) == [".report.md.tmp", "report.html", "report.md"]


@pytest.mark.parametrize(("body", "key"), [
    ("seeds = 100000000\n", "seeds"),
    ("seeds = 1" + "0" * 400 + "\n", "seeds"),
    ("seeds = 200\n[grid]\nk_bi = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n"
     "u_rrt = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]\n", "seeds"),
    ("seeds = 2\n[grid]\nk_bi = [" + ", ".join(["2"] * 6000) + "]\n", "[grid] k_bi"),
])
def test_campaign_sizes_are_bounded(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                    body: str, key: str) -> None:
    """Issue 20 item 14: ``seeds = 100000000`` was accepted (and built 10^8 runs)."""
    path = tmp_path / "big.toml"
    path.write_text(f'scenario = "{PAPER}"\nplanners = ["rrt"]\n{body}')
    t0 = time.perf_counter()
    line = _one_line_exit_2(["campaign", str(path), "-o", str(tmp_path / "out"), "--quiet"],
                            capsys, f"{path}: {key}:", "10000")
    assert time.perf_counter() - t0 < 10.0 and len(line) < 400
    assert not (tmp_path / "out").exists()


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
