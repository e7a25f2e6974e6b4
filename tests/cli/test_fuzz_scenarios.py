"""A bad-input sweep: scenario values fuzzed by hypothesis never end in a traceback.

Each example replaces one to three values of a tiny paper scenario (20 vertices per tree) with
numbers of any size and sign, NaN and infinities, strings, booleans or lists, and runs
``ffplan plan`` in-process: the exit code is 0, 1 or 2, and an exit 2 is one line on stderr.
"""

from __future__ import annotations

import math
import tempfile
import tomllib
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ffplan.cli import main

ROOT = Path(__file__).resolve().parents[2]
BASE = tomllib.loads((ROOT / "models" / "scenarios" / "paper_planar.toml").read_text())
BASE["planner"].update(n_vertices=20, batch_size=8, exact_arrival=False)

KEYS = [
    ("robot", "base_mass"), ("robot", "base_inertia"), ("robot", "base_mass_scale"),
    ("robot", "end_effector"), ("robot", "base"),
    ("start", "joints"), ("start", "base_attitude"),
    ("goal", "end_effector"), ("goal", "base_attitude"), ("goal", "joints"),
    ("goal", "end_effector_attitude"),
    ("tolerance", "end_effector"), ("tolerance", "base_attitude"),
    ("obstacle", "center"), ("obstacle", "size"), ("obstacle", "rotation"),
    ("obstacle", "shape"), ("obstacle", "radius"),
    ("planner", "n_vertices"), ("planner", "k_rk"), ("planner", "t_rk"), ("planner", "k_bi"),
    ("planner", "u_rrt"), ("planner", "g_rrt"), ("planner", "h_rrt"), ("planner", "zeta"),
    ("planner", "seed"), ("planner", "collision"), ("planner", "batch_size"),
    ("planner", "smoothing_window"), ("planner", "attitude_range_deg"),
    ("planner", "joint_rate_range"), ("planner", "self_collision"),
    ("planner", "control_subset"), ("planner", "exact_arrival"), ("planner", "clearance"),
    ("planner", "algorithm"), ("planner", "rrt_n_vertices"),
    ("limits", "torque"), ("trajectory", "duration"), ("trajectory", "sample_dt"),
    ("limits", "joint_velocity"), ("trajectory", "timing"),
]

special = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e300, -1e300, 1e-300,
                           2.0**63, 6.3, -1.0])
numbers = st.one_of(st.integers(-3, 40), st.integers(-(2**70), 2**70),
                    st.floats(-1e3, 1e3, allow_nan=False), special)
scalars = st.one_of(numbers, st.text(max_size=4), st.booleans())
values = st.one_of(scalars, st.lists(numbers, max_size=4),
                   st.lists(st.lists(numbers, max_size=3), max_size=3))


def _apply(data: dict[str, Any], key: tuple[str, str], value: Any) -> None:
    section, name = key
    table = data["obstacles"][0] if section == "obstacle" else data.setdefault(section, {})
    table[name] = value


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(changes=st.lists(st.tuples(st.sampled_from(KEYS), values), min_size=1, max_size=3))
def test_fuzzed_scenario_values_never_crash(changes: list[tuple[tuple[str, str], Any]],
                                            tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    data = tomllib.loads(tomli_w.dumps(BASE))
    for key, value in changes:
        _apply(data, key, value)
    try:
        text = tomli_w.dumps(data)
    except (TypeError, ValueError, OverflowError):  # not representable in TOML (2**70)
        return
    case = Path(tempfile.mkdtemp(dir=tmp_path))
    scenario = case / "s.toml"
    scenario.write_text(text)
    code = main(["plan", str(scenario), "-o", str(case / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code in (0, 1, 2), (changes, err)
    assert "Traceback" not in err
    if code == 2:
        assert len(err.strip().splitlines()) == 1, err
        assert not (case / "out").exists()


INTEGER_KEYS = ["n_vertices", "k_rk", "k_bi", "seed", "h_rrt", "batch_size", "control_subset",
                "rrt_n_vertices", "smoothing_window"]


@pytest.mark.parametrize("key", INTEGER_KEYS)
@pytest.mark.parametrize("value", [2**53, 2**63 - 1, -(2**63)])
def test_integer_settings_at_the_toml_extremes_never_crash(key: str, value: int, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]
                                                           ) -> None:
    """TOML integers reach ±2**63: each is refused with one line or planned, never an overflow."""
    data = tomllib.loads(tomli_w.dumps(BASE))
    data["planner"][key] = value
    scenario = tmp_path / "s.toml"
    scenario.write_text(tomli_w.dumps(data))
    code = main(["plan", str(scenario), "-o", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code in (0, 1, 2), err
    if code == 2:
        assert len(err.strip().splitlines()) == 1, err
        assert key in err
