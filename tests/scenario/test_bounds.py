"""Every path into the options meets the same checks: a file, with_overrides, the dataclasses.

Issue 20, item 8: ``with_overrides`` skipped the per-key range checks (``n_vertices=-1``,
``n_vertices=2.5`` and ``seed=-5`` were accepted) and ``BiRRTOptions(n_vertices=-5)`` was too.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest

from ffplan.collision import CollisionOptions
from ffplan.dynamics.system import SystemOptions
from ffplan.errors import OptionError, ScenarioError
from ffplan.planning.birrt import BiRRTOptions
from ffplan.scenario import PLANNER_KEYS, load_scenario, parse_scenario
from ffplan.scenario.settings import PlannerSettings

PAPER = Path(__file__).resolve().parents[2] / "models" / "scenarios" / "paper_planar.toml"
DATA = {"robot": {"model": "paper_planar_2dof"}, "start": {"joints": [0.982, -2.608]},
        "goal": {"joints": [0.1, -1.5], "base_attitude": [0.3]}}

#: a value each key refuses (several kinds of wrong: range, type, size)
BAD: list[tuple[str, Any]] = [
    ("n_vertices", -1), ("n_vertices", 2.5), ("n_vertices", 10**400), ("n_vertices", "50"),
    ("seed", -5), ("seed", 10**30), ("seed", True), ("k_bi", -1), ("batch_size", 0),
    ("max_iterations_factor", 0), ("k_rk", 7), ("k_rk", 20_000), ("t_rk", 0.0),
    ("t_rk", 1e300), ("t_rk", float("nan")), ("u_rrt", -1.0), ("g_rrt", 1.0),
    ("zeta", [0, 0, 1e308, 1e308]), ("zeta", [0, 0, 0, 0]), ("zeta", [1, 1]),
    ("attitude_range_deg", 200.0), ("joint_rate_range", 1e300), ("omega_range", -1.0),
    ("control_subset", -1), ("collision", "fcl"), ("h_rrt", 0), ("self_collision", 1),
    ("clearance", -0.1), ("smoothing_window", 0), ("exact_arrival", "yes"),
    ("rrt_n_vertices", 1), ("algorithm", "prm"), ("algorithm", 5),
]


@pytest.mark.parametrize("key,value", BAD, ids=[f"{k}={v!r}"[:40] for k, v in BAD])
def test_the_api_refuses_what_the_file_refuses_with_the_same_message(key: str, value: Any):
    with pytest.raises(ScenarioError) as from_file:
        parse_scenario({**DATA, "planner": {key: value}})
    scenario = parse_scenario(DATA)
    with pytest.raises(OptionError) as from_api:
        scenario.with_overrides(**{key: value})
    assert from_api.value.field == key
    assert str(from_file.value) == f"<scenario>: [planner] {key}: {from_api.value.message}"


def test_with_overrides_refuses_the_values_of_the_issue():
    sc = load_scenario(PAPER)
    for kw, text in (({"n_vertices": -1}, "must be ≥ 2"), ({"n_vertices": 2.5}, "integer"),
                     ({"seed": -5}, "must be ≥ 0"), ({"seed": 10**30}, r"2\*\*53")):
        with pytest.raises(OptionError, match=text):
            sc.with_overrides(**kw)


def test_an_integer_valued_float_is_stored_as_an_integer():
    sc = load_scenario(PAPER).with_overrides(n_vertices=60.0, seed=3.0)
    assert sc.planner.n_vertices == 60 and type(sc.planner.n_vertices) is int
    assert type(sc.planner.seed) is int
    assert sc.planner.system.zeta == (0.0, 0.0, 1.0, 1.0)


@pytest.mark.parametrize("make,field", [
    (lambda: BiRRTOptions(n_vertices=-5), "n_vertices"),
    (lambda: BiRRTOptions(seed=10**30), "seed"),
    (lambda: BiRRTOptions(batch_size=0), "batch_size"),
    (lambda: SystemOptions(t_rk_s=1e300), "t_rk_s"),
    (lambda: SystemOptions(zeta=(0.0, 0.0, 1e308, 1e308)), "zeta"),
    (lambda: SystemOptions(g_rrt=2.0), "g_rrt"),
    (lambda: CollisionOptions(h_rrt=0), "h_rrt"),
    (lambda: CollisionOptions(margin_m=-1.0), "margin_m"),
    (lambda: PlannerSettings(rrt_n_vertices=1), "rrt_n_vertices"),
    (lambda: PlannerSettings(algorithm="prm"), "algorithm"),
])
def test_options_built_directly_are_checked(make: Any, field: str):
    with pytest.raises(OptionError) as err:
        make()
    assert err.value.field == field


def test_every_planner_key_is_checked_by_its_field():
    """No key escapes the checks: each refuses a value of the wrong type."""
    sc = parse_scenario(DATA)
    for key in PLANNER_KEYS:
        with pytest.raises(OptionError):
            sc.with_overrides(**{key: object()})


@pytest.mark.parametrize("field,value,key", [
    ("duration_s", 1e300, "[trajectory] duration"), ("sample_dt_s", 1e300,
                                                      "[trajectory] sample_dt"),
    ("sample_dt_s", 0.0, "[trajectory] sample_dt"), ("tol_end_effector_m", -1.0,
                                                     "[tolerance] end_effector"),
    ("base_mass", float("nan"), "[robot] base_mass"),
])
def test_a_scenario_copied_through_the_api_meets_the_files_bounds(field: str, value: float,
                                                                  key: str):
    import dataclasses

    sc = load_scenario(PAPER)
    with pytest.raises(ScenarioError, match=f"paper_planar.toml: {re.escape(key)}: "):
        dataclasses.replace(sc, **{field: value})
