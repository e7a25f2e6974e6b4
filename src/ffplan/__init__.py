"""ffplan: motion planning for an arm on a free-floating satellite (bi-directional RRT)."""

from ffplan.cli.support import exit_on_signal
from ffplan.errors import (
    FfplanError,
    InfeasibleStartError,
    ModelError,
    OutputError,
    ScenarioError,
    UnreachableGoalError,
)

with exit_on_signal():  # Ctrl-C or SIGTERM while the libraries load: one line, 130 / 143
    from ffplan import _blas  # noqa: F401 - one BLAS thread: results independent of the cores
    from ffplan.planning import BiRRTOptions, PlannerResult
    from ffplan.run.plan import PlanOutcome, plan
    from ffplan.run.summary import RunSummary
    from ffplan.run.verify import Verification, verify_run
    from ffplan.scenario import Scenario, load_scenario

__all__ = [
    "BiRRTOptions",
    "FfplanError",
    "InfeasibleStartError",
    "ModelError",
    "OutputError",
    "PlanOutcome",
    "PlannerResult",
    "RunSummary",
    "Scenario",
    "ScenarioError",
    "UnreachableGoalError",
    "Verification",
    "load_scenario",
    "plan",
    "verify_run",
]
