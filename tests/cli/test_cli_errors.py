"""Exit codes 2 and 3 beyond scenarios: compose arguments, internal errors, --help."""

from __future__ import annotations

import io
import re
import sys
from pathlib import Path

import pytest

from ffplan.cli import main

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"


@pytest.mark.parametrize("args, key", [
    (["--mount", "nan", "0", "0", "0", "0", "0"], "--mount"),
    (["--mount", "0", "0", "inf", "0", "0", "0"], "--mount"),
    (["--satellite-mass", "-3"], "--satellite-mass"),
    (["--satellite-mass", "nan"], "--satellite-mass"),
    (["--satellite-size", "1", "0", "1"], "--satellite-size"),
])
def test_compose_refuses_non_finite_numbers(args: list[str], key: str, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "chaser.urdf"
    assert main(["compose", "--arm", "ur5", "-o", str(out), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0]
    assert not out.exists()


def test_an_internal_error_is_exit_3_with_a_short_report(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise ValueError("`x` must contain at least 2 elements.")

    monkeypatch.setattr("ffplan.run.plan.plan", broken)
    out = tmp_path / "out"
    code = main(["plan", str(PAPER), "-o", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 3
    (line,) = err.strip().splitlines()
    assert line.startswith("ffplan: internal error: ValueError") and "report" in line
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_help_names_the_exit_codes_not_design_md(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert "DESIGN" not in text
    assert "3 internal error" in " ".join(text.split())


def test_a_usage_error_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


@pytest.mark.parametrize("count", ["0", "-1", "257", "two", "1.5"])
def test_threads_must_be_a_count_from_1_to_256(count: str, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["plan", str(PAPER), "-o", str(out), "--threads", count]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--threads" in err[0] and "from 1 to 256" in err[0]
    assert not out.exists()


URDF = (ROOT / "models" / "paper_planar_2dof.urdf").read_text()


@pytest.mark.parametrize("text, expect", [
    (URDF[:700], "cannot parse URDF"),
    (URDF.replace('upper="2.6179938779914944"', 'upper="nan"', 1), "not a valid float"),
    ("not xml at all", "cannot parse URDF"),
    (URDF.replace('<mass value="60.0"/>', '<mass value="-60.0"/>', 1), "negative mass"),
    (URDF.replace('lower="-2.6179938779914944" upper="2.6179938779914944"',
                  'lower="1" upper="-1"', 1), "lower limit is not below"),
])
def test_info_on_a_broken_urdf_is_one_line_without_urdfdom_output(
        text: str, expect: str, tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    assert main(["info", str(path)]) == 2
    out, err = capfd.readouterr()
    (line,) = err.strip().splitlines()  # urdfdom's own "Error: ... at line N" lines are gone
    assert expect in line and str(path) in line and out == ""


def test_info_on_a_scenario_file_says_to_use_gap(capfd: pytest.CaptureFixture[str]) -> None:
    path = Path(__file__).resolve().parents[2] / "models" / "scenarios" / "paper_planar.toml"
    assert main(["info", str(path)]) == 2
    out, err = capfd.readouterr()
    (line,) = err.strip().splitlines()
    assert "is a scenario file" in line and "--gap" in line and out == ""


def test_a_scenario_with_a_byte_order_mark_loads(tmp_path: Path) -> None:
    from ffplan.scenario import load_scenario

    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + PAPER.read_bytes())
    assert load_scenario(path).name == "paper_planar"


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_bar_shows_the_time_and_memory_estimates(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    text = PAPER.read_text().replace(  # the bar of the tree growth; no arrival stage after it
        "n_vertices = 50000", "n_vertices = 30\nbatch_size = 8\nexact_arrival = false")
    (tmp_path / "s.toml").write_text(text)
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    assert main(["plan", str(tmp_path / "s.toml"), "-o", str(tmp_path / "out")]) in (0, 1)
    bar = terminal.getvalue()
    assert re.search(r"growing trees \(≈ [\d.]+ s, [\d.]+ MB\)", bar), bar
