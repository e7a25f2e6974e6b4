"""Steering tasks built from the bundled scenarios: the goal attitude placed a set angle from
what the straight joint path leaves (the goal joints are re-solved at each goal attitude)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from ffplan.optimize.gap import straight_path_attitude
from ffplan.scenario import Scenario, load_scenario, parse_scenario, scenario_toml
from ffplan.scenario.problem import Problem, load_problem

SCENARIOS = Path(__file__).resolve().parents[2] / "models" / "scenarios"


def with_gap(name: str, gap_deg: float, axis: tuple[float, ...] = (0.0, 0.0, 1.0),
             **planner: Any) -> tuple[Scenario, Problem]:
    """The bundled scenario ``name`` with its goal attitude ``gap_deg`` from the straight path."""
    sc = load_scenario(SCENARIOS / f"{name}.toml")
    raw = scenario_toml(sc)
    raw["planner"].update(planner)
    ax = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    for _ in range(4):
        sc = parse_scenario(raw, sc.path)
        p = load_problem(sc)
        end = straight_path_attitude(p.chaser, p.start_joints, p.goal_joints, p.start_att)
        if p.chaser.kind.tangent_dim == 1:  # a turn about z
            goal = [float(end[0] + np.deg2rad(gap_deg))]
        else:
            rot = Rotation.from_quat(end) * Rotation.from_rotvec(np.deg2rad(gap_deg) * ax)
            goal = [float(x) for x in rot.as_euler("ZYX")]
        raw["goal"]["base_attitude"] = goal
    sc = parse_scenario(raw, sc.path)
    return sc, load_problem(sc)
