"""ffplan: motion planning for an arm on a free-floating satellite (bi-directional RRT)."""

from ffplan.errors import (
    FfplanError,
    InfeasibleStartError,
    ModelError,
    OutputError,
    ScenarioError,
    UnreachableGoalError,
)
from ffplan.pipeline import PlanOutcome, plan
from ffplan.planning.birrt import BiRRTOptions, PlannerResult
from ffplan.scenario import Scenario, load_scenario
from ffplan.simulation.verify import Verification, verify_run

__all__ = [
    "BiRRTOptions",
    "FfplanError",
    "InfeasibleStartError",
    "ModelError",
    "OutputError",
    "PlanOutcome",
    "PlannerResult",
    "Scenario",
    "ScenarioError",
    "UnreachableGoalError",
    "Verification",
    "load_scenario",
    "plan",
    "verify_run",
]
