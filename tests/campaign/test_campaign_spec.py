"""Campaign files: expansion into runs, run ids, overrides, and bad input (exit 2)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ffplan.campaign.spec import load_campaign, run_id
from ffplan.cli import main
from ffplan.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"


def _write(tmp_path: Path, body: str, name: str = "c.toml") -> Path:
    path = tmp_path / name
    path.write_text(f'scenario = "{PAPER}"\n' + body)
    return path


def test_every_combination_in_order_with_overrides(tmp_path):
    path = _write(tmp_path, """
planners = ["birrt", "apf"]
seeds = 2
[overrides]
rrt_n_vertices = 1234
"tolerance.end_effector" = 0.02
[grid]
n_vertices = [100, 200]
base_mass_scale = [0.5, 1.5]
""")
    spec = load_campaign(path)
    assert len(spec.runs) == 2 * 2 * 2 * 2
    assert [r.run_id for r in spec.runs[:3]] == [
        "birrt-seed001-n_vertices=100-base_mass_scale=0.5",
        "birrt-seed001-n_vertices=100-base_mass_scale=1.5",
        "birrt-seed001-n_vertices=200-base_mass_scale=0.5",
    ]
    assert len({r.run_id for r in spec.runs}) == len(spec.runs)
    last = spec.runs[-1]
    assert (last.planner, last.seed, last.grid) == ("apf", 2, {"n_vertices": 200,
                                                               "base_mass_scale": 1.5})
    sc = last.scenario()
    assert sc.planner.algorithm == "apf" and sc.planner.seed == 2
    assert sc.planner.n_vertices == 200 and sc.planner.rrt_n_vertices == 1234
    assert sc.base_mass_scale == 1.5
    assert sc.tol_end_effector_m == 0.02
    assert last.scenario_raw["robot"]["base_mass_scale"] == 1.5
    # the base scenario file itself is untouched and fingerprints tell runs apart
    assert spec.runs[0].fingerprint != spec.runs[1].fingerprint
    assert load_campaign(path).runs[5].fingerprint == spec.runs[5].fingerprint


def test_seed_list_and_defaults(tmp_path):
    spec = load_campaign(_write(tmp_path, "seeds = [7, 3]\n"))
    assert [r.run_id for r in spec.runs] == ["birrt-seed007", "birrt-seed003"]
    assert spec.name == "c"


def test_run_ids_are_safe_directory_names():
    rid = run_id("birrt", 1, {"zeta": [0.0, 0.0, 1.0, 1.0], "tolerance.end_effector": 0.005})
    assert rid == "birrt-seed001-zeta=0_0_1_1-tolerance.end_effector=0.005"
    assert "/" not in run_id("rrt", 2, {"x": "a/b c"})


def test_bundled_paper_campaigns_load():
    sizes = {"table3": 3, "table4": 88, "table5": 3}
    for name, count in sizes.items():
        spec = load_campaign(ROOT / "models" / "campaigns" / f"{name}.toml")
        assert len(spec.runs) == count
    t3 = load_campaign(ROOT / "models" / "campaigns" / "table3.toml")
    rrt = next(r for r in t3.runs if r.planner == "rrt").scenario()
    assert rrt.planner.rrt_n_vertices == 65_000 and rrt.planner.n_vertices == 50_000


BAD = {
    "malformed": ("planners = [\n", "malformed TOML"),
    "unknown planner": ('planners = ["birrt", "prm"]\n', "unknown planner 'prm'"),
    "unknown grid key": ("[grid]\nbogus = [1, 2]\n", "unknown grid key 'bogus'"),
    "grid sets the seed": ("[grid]\nseed = [1, 2]\n", "'seed'"),
    "bad grid value": ("[grid]\nn_vertices = [100, -5]\n", "n_vertices"),
    "grid not a list": ("[grid]\nn_vertices = 100\n", "non-empty list"),
    "zero seeds": ("seeds = 0\n", "seeds"),
    "unknown top key": ("planner = 'birrt'\n", "unknown key"),
    "unknown section key": ('[overrides]\n"goal.nope" = 1\n', "unknown scenario key"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_campaign_exit_2_one_line_nothing_written(case, tmp_path, capsys):
    body, expected = BAD[case]
    path = _write(tmp_path, body)
    out = tmp_path / "out"
    code = main(["campaign", str(path), "-o", str(out), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("ffplan: error:") and expected in err[0]
    assert str(path) in err[0]
    assert not out.exists()


def test_missing_files_exit_2(tmp_path, capsys):
    assert main(["campaign", str(tmp_path / "none.toml"), "-o", str(tmp_path / "o")]) == 2
    path = tmp_path / "c.toml"
    path.write_text('scenario = "nowhere.toml"\n')
    assert main(["campaign", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "campaign file not found" in err and "nowhere.toml" in err


def test_load_errors_are_scenario_errors(tmp_path):
    with pytest.raises(ScenarioError, match="unknown grid key"):
        load_campaign(_write(tmp_path, "[grid]\nfoo = [1]\n"))
