"""Small run directories (planar paper scenario, UR5, planar capture), planned once a session."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from ffplan.robot import models_dir
from ffplan.run.plan import plan
from ffplan.run.rundir import write_run
from ffplan.scenario import load_scenario

UR5_SCENARIO = """
name = "ur5_small"

[robot]
model = "ur5_chaser"

[start]
joints = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
base_attitude = [0.0, 0.0, 0.0]

[goal]
joints = [0.3, -1.4, 1.4, -1.5, -1.57, 0.2]
base_attitude = [0.02, 0.01, 0.0]

[[obstacles]]
shape = "box"
center = [1.7, 0.25, -0.1]
size = [0.6, 0.6, 0.6]

[[obstacles]]
shape = "sphere"
center = [1.2, -0.9, 0.3]
radius = 0.15

[planner]
n_vertices = 150
u_rrt = 2.0
g_rrt = -2.0
control_subset = 8
seed = 1
exact_arrival = false
"""


@pytest.fixture(scope="session")
def planar_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The paper's scenario with small trees and no exact arrival (it misses the tolerances)."""
    scenario = load_scenario(models_dir() / "scenarios" / "paper_planar.toml")
    outcome = plan(scenario.with_overrides(n_vertices=800, batch_size=8, exact_arrival=False),
                   n_threads=1)
    return write_run(outcome, tmp_path_factory.mktemp("viz") / "planar")


@pytest.fixture(scope="session")
def ur5_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A six-DoF free-flyer run with goal joints given directly and tiny trees.

    No exact arrival (it took 25 s of CPU to fail, then the arrival stage steered): the run
    misses the tolerances, which the figure and replay tests that read it do not need.
    """
    base = tmp_path_factory.mktemp("viz3d")
    path = base / "ur5_small.toml"
    path.write_text(UR5_SCENARIO)
    outcome = plan(load_scenario(path), n_threads=1)
    return write_run(outcome, base / "run")


@pytest.fixture(scope="session")
def mass_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[float, Path]:
    """The paper's scenario with the satellite mass and inertia scaled by 0.5, 1, 1.5 (Table V).

    Small trees (the plans may miss the tolerances), keyed by the scale.
    """
    scenario = load_scenario(models_dir() / "scenarios" / "paper_planar.toml")
    base = tmp_path_factory.mktemp("mass")
    runs = {}
    for scale in (0.5, 1.0, 1.5):
        scaled = dataclasses.replace(scenario, base_mass_scale=scale)
        outcome = plan(scaled.with_overrides(n_vertices=300, batch_size=8, exact_arrival=False),
                       n_threads=1)
        runs[scale] = write_run(outcome, base / f"scale{scale:g}")
    return runs


@pytest.fixture(scope="session")
def capture_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The planar capture planar_spin_2: a target spinning at 2 deg/s, met at t_c = 20 s.

    One obstacle on the target and one still; about 3 s to plan.
    """
    scenario = load_scenario(models_dir() / "scenarios" / "capture" / "planar_spin_2.toml")
    return write_run(plan(scenario, n_threads=1), tmp_path_factory.mktemp("capture") / "run")
