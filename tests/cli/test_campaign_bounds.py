"""A campaign's grid values meet the scenario's bounds: one line, exit 2 (issue 20, item 13).

A 400-digit integer in a grid ended in exit 3 (an OverflowError converting it to a float).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ffplan.cli import main

ROOT = Path(__file__).resolve().parents[2]
PAPER = (ROOT / "models" / "scenarios" / "paper_planar.toml").read_text()
DIGITS_400 = "9" * 400


@pytest.mark.parametrize("key,named", [("n_vertices", "[planner] n_vertices"),
                                       ("t_rk", "[planner] t_rk"),
                                       ("base_inertia", "[robot] base_inertia")])
def test_a_400_digit_grid_value_is_bad_input(key: str, named: str, tmp_path: Path,
                                             capfd: pytest.CaptureFixture[str]):
    (tmp_path / "s.toml").write_text(PAPER)
    (tmp_path / "c.toml").write_text(
        f'scenario = "s.toml"\nseeds = [1]\n[grid]\n{key} = [{DIGITS_400}]\n')
    code = main(["campaign", str(tmp_path / "c.toml"), "-o", str(tmp_path / "out"), "--quiet"])
    lines = capfd.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(lines) == 1 and named in lines[0] and "Traceback" not in lines[0]
    assert not (tmp_path / "out").exists()
