"""``ffplan figures`` and ``replay --html`` write nothing through a link of a run directory.

Regression tests of issue 20 item 5: in a copied or crafted run directory, ``figures ->
/elsewhere`` had the figures written elsewhere, and the fixed temporaries
``.replay.html.tmp -> victim`` and ``figures/.fig07_joints.png.tmp -> victim`` overwrote the
victim.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from ffplan.cli import main
from ffplan.run.owned import umask


@pytest.fixture()
def run(planar_run: Path, tmp_path: Path) -> Path:
    """A copy of the planar run that a test may craft."""
    return Path(shutil.copytree(planar_run, tmp_path / "run", ignore=shutil.ignore_patterns(
        "figures", "replay.html")))


@pytest.fixture()
def victim(tmp_path: Path) -> Path:
    path = tmp_path / "victim.txt"
    path.write_text("precious")
    return path


def _refused(argv: list[str], capsys: pytest.CaptureFixture[str], path: Path) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "symbolic link" in err[0], err


def test_figures_into_a_linked_figures_folder_are_refused(
        run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (run / "figures").symlink_to(elsewhere)
    _refused(["figures", str(run), "--paper-figs", "7"], capsys, run / "figures")
    assert os.listdir(elsewhere) == []


def test_a_planted_figure_temporary_is_not_written_through(
        run: Path, victim: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (run / "figures").mkdir()
    (run / "figures" / ".fig07_joints.png.tmp").symlink_to(victim)
    assert main(["figures", str(run), "--paper-figs", "7"]) == 0
    figure = run / "figures" / "fig07_joints.png"
    assert capsys.readouterr().out.split() == [str(figure)]
    assert victim.read_text() == "precious"
    assert figure.is_file() and not figure.is_symlink()
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(os.listdir(run / "figures")) == [".fig07_joints.png.tmp", "fig07_joints.png"]


def test_a_figure_that_is_a_link_is_refused(run: Path, victim: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    (run / "figures").mkdir()
    (run / "figures" / "fig07_joints.png").symlink_to(victim)
    _refused(["figures", str(run), "--paper-figs", "7"], capsys,
             run / "figures" / "fig07_joints.png")
    assert victim.read_text() == "precious"


@pytest.mark.slow
def test_a_planted_replay_temporary_is_not_written_through(
        run: Path, victim: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (run / ".replay.html.tmp").symlink_to(victim)
    assert main(["replay", str(run), "--html"]) == 0
    assert capsys.readouterr().out.strip() == str(run / "replay.html")
    assert victim.read_text() == "precious"
    page = run / "replay.html"
    assert page.is_file() and not page.is_symlink() and page.stat().st_size > 100_000
    assert page.stat().st_mode & 0o777 == 0o666 & ~umask()
    assert not [p for p in os.listdir(run) if p.startswith(".replay.html.") and p.endswith(
        ".tmp") and p != ".replay.html.tmp"]  # no temporary of its own left


def test_a_replay_page_that_is_a_link_is_refused(run: Path, victim: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    (run / "replay.html").symlink_to(victim)
    _refused(["replay", str(run), "--html"], capsys, run / "replay.html")
    assert victim.read_text() == "precious"
