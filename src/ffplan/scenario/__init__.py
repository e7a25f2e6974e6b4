"""The scenario: a TOML file read into typed options, and turned into a problem to plan.

``load_scenario(path)`` reads and validates a scenario file (docs/scenario.md);
``load_problem(scenario)`` loads the robot and checks start and goal.
"""

from __future__ import annotations

from ffplan.scenario.fields import read_toml
from ffplan.scenario.model import Scenario, scenario_toml
from ffplan.scenario.reader import SCENARIO_KEYS, load_scenario, parse_scenario
from ffplan.scenario.settings import PLANNER_KEYS, PlannerSettings, planner_names
from ffplan.scenario.target import TargetSettings

__all__ = ["PLANNER_KEYS", "SCENARIO_KEYS", "PlannerSettings", "Scenario", "TargetSettings",
           "load_scenario", "parse_scenario", "planner_names", "read_toml", "scenario_toml"]
