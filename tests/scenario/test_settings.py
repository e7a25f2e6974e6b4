"""The typed scenario: one key table, one set of defaults, written back as it was read."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ffplan.errors import ScenarioError
from ffplan.scenario import (
    PLANNER_KEYS,
    SCENARIO_KEYS,
    load_scenario,
    parse_scenario,
    planner_names,
    scenario_toml,
)
from ffplan.scenario.settings import INTERNAL_FIELDS, field_paths

SCENARIOS = Path(__file__).resolve().parents[2] / "models" / "scenarios"
ALL = sorted(SCENARIOS.glob("*.toml")) + sorted((SCENARIOS / "suite").glob("*.toml"))


def test_every_option_field_is_a_scenario_key_or_declared_internal():
    reachable = {spec.path for spec in PLANNER_KEYS.values()}
    fields = set(field_paths())
    assert reachable <= fields, reachable - fields  # no key points to a field that is gone
    assert fields - reachable == set(INTERNAL_FIELDS)
    assert "tree.max_iterations_factor" in reachable  # reachable from a scenario now


def test_a_scenario_without_planner_settings_gets_the_documented_defaults():
    """The defaults live in the modules' options; these are the values docs/scenario.md and
    the README promise (the paper's, plus ffplan's own), as a resolved scenario.toml writes
    them. Before the redesign two copies disagreed (60° against π)."""
    sc = parse_scenario({"robot": {"model": "paper_planar_2dof"},
                         "start": {"joints": [0.982, -2.608]},
                         "goal": {"joints": [0.1, -1.5], "base_attitude": [0.3]}})
    table = sc.planner.scenario_table()
    assert table == {
        "algorithm": "birrt", "n_vertices": 50_000, "k_bi": 2, "batch_size": 32, "seed": 1,
        "max_iterations_factor": 20, "k_rk": 10, "t_rk": 0.01, "u_rrt": 0.5, "g_rrt": -5.0,
        "zeta": [0.0, 0.0, 1.0, 1.0], "attitude_range_deg": 60.0, "joint_rate_range": 1.0,
        "omega_range": 0.1, "control_subset": 0, "collision": "coal", "h_rrt": 10,
        "clearance": 0.005, "self_clearance": 0.0, "smoothing_window": 25,
        "exact_arrival": True}
    assert sc.planner.collision.self_collision is None  # the base kind decides
    assert sc.planner.system.attitude_range_rad == math.radians(60.0)


@pytest.mark.parametrize("path", ALL, ids=lambda p: p.stem)
def test_a_written_scenario_reads_back_the_same(path: Path):
    sc = load_scenario(path)
    again = parse_scenario(scenario_toml(sc), path)
    for name in ("start_joints", "start_attitude", "goal_attitude", "goal_joints",
                 "goal_end_effector", "goal_end_effector_attitude", "torque_limits"):
        a, b = getattr(sc, name), getattr(again, name)
        assert (a is None and b is None) or np.array_equal(a, b), name
    assert again.planner == sc.planner
    assert again.kind is sc.kind and again.model == sc.model
    assert len(again.obstacles) == len(sc.obstacles)
    for a, b in zip(sc.obstacles, again.obstacles, strict=True):
        assert a.shape == b.shape and a.name == b.name
        assert np.allclose(a.center, b.center) and np.allclose(a.rotation_zyx, b.rotation_zyx)
        for attr in ("size", "scale"):
            va, vb = getattr(a, attr), getattr(b, attr)
            assert (va is None and vb is None) or np.allclose(va, vb)
        assert (a.radius, a.length, a.file) == (b.radius, b.length, b.file)


def test_overrides_use_the_scenario_names_and_units():
    sc = load_scenario(SCENARIOS / "paper_planar.toml").with_overrides(
        t_rk=0.02, attitude_range_deg=90.0, clearance=0.01, n_vertices=123, seed=None)
    assert sc.planner.system.t_rk_s == 0.02
    assert sc.planner.system.attitude_range_rad == math.radians(90.0)
    assert sc.planner.collision.margin_m == 0.01
    assert sc.planner.tree.n_vertices == 123
    assert sc.planner.seed == load_scenario(SCENARIOS / "paper_planar.toml").planner.seed
    with pytest.raises(KeyError, match="unknown \\[planner\\] key 'nope'"):
        sc.with_overrides(nope=1)


@pytest.mark.parametrize("key,value,message", [
    ("k_rk", 7, "must be even"),
    ("k_rk", 20_000, "must be ≤ 10000"),
    ("g_rrt", 1.0, "must be < 0"),
    ("zeta", [0, 0, 0, 0], "ζ3 or ζ4 > 0"),
    ("algorithm", "prm", "unknown planner 'prm'; valid: "),
    ("collision", "bullet", "unknown method 'bullet'; valid: coal, points"),
    ("clearance", -1.0, "must be ≥ 0 (m)"),
    ("n_vertices", 1, "must be ≥ 2"),
    ("attitude_range_deg", 200.0, "must be ≤ 180"),
    ("exact_arrival", 1, "expected true or false"),
    ("max_iterations_factor", 0, "must be > 0"),
])
def test_a_bad_planner_value_names_its_key(key: str, value: object, message: str):
    data = {"robot": {"model": "paper_planar_2dof"}, "start": {"joints": [0.982, -2.608]},
            "goal": {"joints": [0.1, -1.5], "base_attitude": [0.3]}, "planner": {key: value}}
    with pytest.raises(ScenarioError, match=f"\\[planner\\] {key}: .*{message[:12]}"):
        parse_scenario(data)


def test_the_planner_choices_are_the_registrys():
    names = planner_names()
    assert {"birrt", "rrt", "apf", "optimize"} <= set(names)
    assert SCENARIO_KEYS["planner"] == tuple(PLANNER_KEYS)


def test_the_point_method_refuses_obstacles_other_than_boxes():
    data = {"robot": {"model": "paper_planar_2dof"}, "start": {"joints": [0.982, -2.608]},
            "goal": {"joints": [0.1, -1.5], "base_attitude": [0.3]},
            "planner": {"collision": "points"},
            "obstacles": [{"shape": "box", "center": [0.9, 0.0], "size": [0.1, 0.1]},
                          {"shape": "sphere", "center": [0.5, 0.5], "radius": 0.05}]}
    with pytest.raises(ScenarioError, match=r"\[planner\] collision: .*box .*sphere"):
        parse_scenario(data)
    data["obstacles"].pop()
    assert parse_scenario(data).planner.collision.method == "points"
