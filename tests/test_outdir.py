"""The output location: checked before planning, replaced only if a run directory, swapped safely.

Regression tests of issue 13: ``--overwrite`` deleted any directory (a thesis.txt with it),
``-o "$PWD" --overwrite`` emptied the current directory, an interrupt between the two renames
left OUTDIR missing, killed runs left hidden siblings for good, run directories were 0700.

Regression tests of issue 20 item 1: any ``.OUTDIR.`` + 8 characters holding run-file names was
taken for a stale temporary and removed (a user's ``.run.snapshot``, ``.run.20240101``), even
when the plan was refused.
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import ffplan.run.outdir as outdir_module
from ffplan.cli import main
from ffplan.errors import OutputError
from ffplan.robot import models_dir
from ffplan.run.outdir import reserve_outdir
from ffplan.run.owned import MARKER, write_marker
from ffplan.run.plan import PlanOutcome, plan
from ffplan.run.rundir import _write_files, write_run
from ffplan.scenario import load_scenario

PAPER = models_dir() / "scenarios" / "paper_planar.toml"


@pytest.fixture(scope="module")
def outcome() -> PlanOutcome:
    return plan(load_scenario(PAPER).with_overrides(n_vertices=50, batch_size=8,
                                                    exact_arrival=False), n_threads=1)


def _files(path: Path) -> dict[str, bytes]:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*"))
            if p.is_file()}


def _siblings(path: Path) -> list[str]:
    return sorted(p.name for p in path.parent.iterdir() if p.name.startswith(f".{path.name}."))


def test_overwrite_replaces_a_run_directory(outcome: PlanOutcome, tmp_path: Path) -> None:
    out = write_run(outcome, tmp_path / "run")
    (out / "trajectory.csv").write_text("stale")
    (out / "figures").mkdir()
    (out / "figures" / "fig07_joints.png").write_bytes(b"png")
    write_run(outcome, out, overwrite=True)
    assert (out / "trajectory.csv").read_text() != "stale" and not (out / "figures").exists()
    assert _siblings(out) == []


def test_overwrite_refuses_a_run_directory_with_foreign_files(outcome: PlanOutcome,
                                                              tmp_path: Path) -> None:
    out = write_run(outcome, tmp_path / "run")
    (out / "thesis.txt").write_text("years of work")
    with pytest.raises(OutputError, match="thesis.txt"):
        write_run(outcome, out, overwrite=True)
    assert (out / "thesis.txt").read_text() == "years of work"


@pytest.mark.parametrize("summary", ['{"success": true}', "[]", "{", '{"versions": {}}'])
def test_overwrite_needs_the_ffplan_marker(outcome: PlanOutcome, tmp_path: Path,
                                           summary: str) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text(summary)
    with pytest.raises(OutputError, match="not an ffplan run directory"):
        write_run(outcome, out, overwrite=True)
    assert (out / "summary.json").read_text() == summary


def test_an_interrupted_write_keeps_the_old_run(outcome: PlanOutcome, tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    out = write_run(outcome, tmp_path / "run")
    before = _files(out)

    def interrupted(outcome: PlanOutcome, tmp: Path) -> None:
        (tmp / "summary.json").write_text("{}")
        raise KeyboardInterrupt

    monkeypatch.setattr("ffplan.run.rundir._write_files", interrupted)
    monkeypatch.setattr("ffplan.run.plan.plan", lambda *a, **k: outcome)
    code = main(["plan", str(PAPER), "-o", str(out), "--overwrite", "--quiet"])
    assert code == 130 and "interrupted" in capsys.readouterr().err
    assert _files(out) == before and _siblings(out) == []


def test_the_swap_falls_back_to_two_renames(outcome: PlanOutcome, tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    out = write_run(outcome, tmp_path / "run")
    (out / "trajectory.csv").write_text("old")

    class NoExchange:
        def __init__(self, *args: object, **kwargs: object) -> None:
            pass

        class renameat2:  # noqa: N801 - the libc name
            argtypes: list[object] = []

            def __new__(cls, *args: object) -> int:  # type: ignore[misc]
                ctypes.set_errno(errno.EINVAL)
                return -1

    monkeypatch.setattr(outdir_module.ctypes, "CDLL", NoExchange)
    write_run(outcome, out, overwrite=True)
    assert (out / "trajectory.csv").read_text() != "old" and _siblings(out) == []


DEAD = 2**22 + 12345  # above the usual pid_max of 4194304: no such process


def _marked(path: Path, name: str | None = None) -> Path:
    """A folder as a killed ffplan left it: its marker names ``name`` (default: itself)."""
    path.mkdir(exist_ok=True)
    write_marker(path, name)
    return path


def test_stale_siblings_are_cleaned_and_a_lost_run_restored(outcome: PlanOutcome,
                                                            tmp_path: Path) -> None:
    old = write_run(outcome, tmp_path / "old-run")
    out = tmp_path / "run"
    # killed between the two renames of an earlier swap: OUTDIR missing, the old run aside
    old.rename(tmp_path / f".run.ffplan-old-{DEAD}-x1")
    _marked(tmp_path / f".run.ffplan-old-{DEAD}-x1")
    partial = _marked(tmp_path / f".run.ffplan-new-{DEAD}-x2")
    (partial / "trajectory.csv").write_text("half")
    live = _marked(tmp_path / f".run.ffplan-new-{os.getppid()}-x3")  # a writer still running
    legacy = tmp_path / ".run.ab3k_9zq"  # an ffplan < 0.2 name, but nothing proves it ours
    legacy.mkdir()
    (legacy / "summary.json").write_text("{}")
    mine = tmp_path / ".run.notes"  # not ffplan's
    mine.mkdir()
    (mine / "thesis.txt").write_text("mine")
    location = reserve_outdir(out, overwrite=True)
    try:
        assert json.loads((out / "summary.json").read_text())["versions"]["ffplan"]
        assert location.replace and MARKER not in os.listdir(out)
        left = set(_siblings(out)) - {location.tmp.name}
        assert left == {partial.name, live.name, legacy.name, mine.name}  # reserving removes none
        _write_files(outcome, location.tmp)
        location.install()
    except BaseException:
        location.abandon()
        raise
    assert set(_siblings(out)) == {live.name, legacy.name, mine.name}
    assert MARKER not in os.listdir(out) and (mine / "thesis.txt").read_text() == "mine"


@pytest.mark.parametrize("exchange", [True, False])
def test_a_planted_marker_link_is_not_written_through(outcome: PlanOutcome, tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch,
                                                      exchange: bool) -> None:
    out = write_run(outcome, tmp_path / "run")
    victim = tmp_path / "victim"
    victim.write_text("precious")
    (out / MARKER).symlink_to(victim)
    if not exchange:
        monkeypatch.setattr(outdir_module.ctypes, "CDLL", _no_exchange)
    write_run(outcome, out, overwrite=True)
    assert victim.read_text() == "precious"
    assert MARKER not in os.listdir(out) and _siblings(out) == []


def _no_exchange(*args: object, **kwargs: object) -> object:
    raise OSError("no renameat2 here")


@pytest.mark.parametrize("name", [".run.snapshot", ".run.20240101", f".run.ffplan-new-{DEAD}-x",
                                  f".run.ffplan-old-{DEAD}-x", f".run.ffplan-new-{DEAD}-copy"])
@pytest.mark.parametrize("how", ["refused", "overwrite", "unreachable"])
def test_a_users_hidden_copy_of_a_run_is_never_removed(
        outcome: PlanOutcome, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str], name: str, how: str) -> None:
    """Issue 20 item 1: ``cp -r run .run.snapshot; ffplan plan s.toml -o run`` deleted it."""
    monkeypatch.chdir(tmp_path)
    run = write_run(outcome, tmp_path / "run")
    copy = tmp_path / name
    shutil.copytree(run, copy)
    if name.endswith("-copy"):  # a copy of a killed run's temporary: its marker names another
        _marked(copy, f".run.ffplan-new-{DEAD}-orig")
    before = _files(copy)
    stale = _marked(tmp_path / f".run.ffplan-new-{DEAD}-zz")  # ffplan's, but a refusal keeps it
    scenario = PAPER
    if how == "unreachable":
        scenario = tmp_path / "far.toml"
        scenario.write_text(PAPER.read_text().replace("end_effector = [1.2, -0.1]",
                                                      "end_effector = [9.0, -0.1]"))
    else:
        monkeypatch.setattr("ffplan.run.plan.plan", lambda *a, **k: outcome)
    argv = ["plan", str(scenario), "-o", "run", "--quiet"]
    code = main(argv + (["--overwrite"] if how != "refused" else []))
    assert code == (2 if how != "overwrite" else 0 if outcome.summary.success else 1)
    assert _files(copy) == before, capsys.readouterr().err
    assert set(_siblings(run)) == {name} | ({stale.name} if code == 2 else set())


@pytest.mark.parametrize("mask, mode", [(0o022, 0o755), (0o027, 0o750), (0o077, 0o700)])
def test_run_directories_honour_the_umask(outcome: PlanOutcome, tmp_path: Path, mask: int,
                                          mode: int) -> None:
    previous = os.umask(mask)
    try:
        out = write_run(outcome, tmp_path / "run")
    finally:
        os.umask(previous)
    assert out.stat().st_mode & 0o777 == mode
    assert (out / "summary.json").stat().st_mode & 0o777 == mode & 0o666


@pytest.mark.parametrize("where", ["/dev/null/x", "afile/x", "/proc/ffplan-cannot-be-here"])
def test_the_location_is_checked_before_planning(where: str, tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "afile").write_text("mine")
    monkeypatch.chdir(tmp_path)

    def not_now(*args: object, **kwargs: object) -> None:
        raise AssertionError("planned before the output location was checked")

    monkeypatch.setattr("ffplan.run.plan.plan", not_now)
    assert main(["plan", str(PAPER), "-o", where, "--quiet"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_missing_parents_are_created_and_removed_again(tmp_path: Path) -> None:
    location = reserve_outdir(tmp_path / "a" / "b" / "run")
    assert location.tmp.parent == tmp_path / "a" / "b"
    location.abandon()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_sigterm_during_planning_keeps_the_old_run(outcome: PlanOutcome, tmp_path: Path) -> None:
    out = write_run(outcome, tmp_path / "run")
    before = _files(out)
    proc = subprocess.Popen([sys.executable, "-m", "ffplan", "plan", str(PAPER), "-o", str(out),
                             "--overwrite", "--quiet", "--n-vertices", "200000"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not _siblings(out) and time.time() < deadline:  # reserved: planning has started
        time.sleep(0.1)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert err.strip().splitlines() == [
        "ffplan: interrupted (SIGTERM); nothing half-written was left"]
    assert _files(out) == before and _siblings(out) == []
