"""ffplan: motion planning for an arm on a free-floating satellite (bi-directional RRT).

The API below loads on first use (``ffplan.plan``, ``from ffplan import plan``): importing
``ffplan`` loads numpy and the error classes only, not Pinocchio, coal or numba, so that
``ffplan --help`` starts at once and a command loads only what it runs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ffplan._lazy import lazy_names, names_of
from ffplan.cli.support import exit_on_signal
from ffplan.errors import (
    FfplanError,
    InfeasibleStartError,
    ModelError,
    OutputError,
    ScenarioError,
    UnreachableGoalError,
)

with exit_on_signal():  # Ctrl-C or SIGTERM while numpy loads: one line, 130 / 143
    from ffplan import _blas  # noqa: F401 - one BLAS thread: results independent of the cores

if TYPE_CHECKING:
    from ffplan.planning import BiRRTOptions, Solution
    from ffplan.run.plan import PlanOutcome, plan
    from ffplan.run.summary import RunSummary
    from ffplan.run.verify import Verification, verify_run
    from ffplan.scenario import Scenario, load_scenario
    from ffplan.task import Task

#: the module of each name loaded on first use
_WHERE = names_of({
    "ffplan.planning": ("BiRRTOptions", "Solution"),
    "ffplan.run.plan": ("PlanOutcome", "plan"),
    "ffplan.run.summary": ("RunSummary",),
    "ffplan.run.verify": ("Verification", "verify_run"),
    "ffplan.scenario": ("Scenario", "load_scenario"),
    "ffplan.task": ("Task",),
})

if not TYPE_CHECKING:  # the libraries load under the same signal handling
    __getattr__ = lazy_names(__name__, _WHERE, guard=exit_on_signal)

__all__ = [
    "BiRRTOptions",
    "FfplanError",
    "InfeasibleStartError",
    "ModelError",
    "OutputError",
    "PlanOutcome",
    "RunSummary",
    "Scenario",
    "ScenarioError",
    "Solution",
    "Task",
    "UnreachableGoalError",
    "Verification",
    "load_scenario",
    "plan",
    "verify_run",
]

