"""A satellite's mass and inertia overrides are bounded as a URDF's links are (exit 2, named)."""

from __future__ import annotations

import pytest

from ffplan.errors import ScenarioError
from ffplan.scenario import parse_scenario

BASE = {"robot": {"model": "paper_planar_2dof"}, "start": {"joints": [0.982, -2.608]},
        "goal": {"joints": [0.5, -2.0], "base_attitude": [0.1]}}


@pytest.mark.parametrize(("key", "value", "message"), [
    ("base_mass", 1e300, r"\[robot\] base_mass: must be ≤ 1e\+09"),
    ("base_mass_scale", 1e300, r"\[robot\] base_mass_scale: must be ≤ 1e\+06"),
    ("base_inertia", 1e300, r"\[robot\] base_inertia: principal moments must be ≤ 1e\+12"),
])
def test_huge_satellite_overrides_name_their_key(key, value, message):
    data = {**BASE, "robot": {**BASE["robot"], key: value}}
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(data)


def test_a_heavy_but_physical_satellite_is_accepted():
    data = {**BASE, "robot": {**BASE["robot"], "base_mass": 5e4, "base_inertia": 2e4}}
    sc = parse_scenario(data)
    assert sc.base_mass == 5e4
