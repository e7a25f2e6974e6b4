"""``[goal] capture_window``: the capture time chosen by a counted search.

The window's :data:`CAPTURE_CANDIDATES` evenly spaced times are planned earliest first; the
first whose plan succeeds (every tolerance and limit) is then refined by
:data:`CAPTURE_REFINEMENTS` bisections between it and the failed time before it, keeping the
earliest time that planned. The search is counted (at most 5 + 3 plans), so it gives the same
time on every machine; it finds a boundary of the times that plan, the earliest one when they
form an interval.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from ffplan._types import FloatArray
from ffplan.errors import FfplanError, InfeasibleStartError, UnreachableGoalError
from ffplan.scenario.model import Scenario

if TYPE_CHECKING:
    from ffplan.run.plan import PlanOutcome

#: capture times tried in a ``[goal] capture_window`` (evenly spaced, ends included)
CAPTURE_CANDIDATES = 5
#: bisections between the first time that plans and the failed time before it
CAPTURE_REFINEMENTS = 3


def capture_times(window: tuple[float, float]) -> FloatArray:
    """The capture times tried first in a window: evenly spaced, earliest first."""
    return np.linspace(window[0], window[1], CAPTURE_CANDIDATES)


@dataclass
class _Search:
    """The plans of a window search so far."""

    scenario: Scenario
    plan_at: Callable[[Scenario], PlanOutcome]
    tried: list[float] = field(default_factory=list)
    planning_s: float = 0.0
    first_error: FfplanError | None = None
    last: PlanOutcome | None = None

    def succeeds(self, t_c: float) -> PlanOutcome | None:
        """The plan at t_c if it succeeds (None: it failed, or its goal could not be set up)."""
        self.tried.append(float(t_c))
        candidate = replace(self.scenario, capture_time_s=float(t_c), capture_window_s=None)
        try:
            outcome = self.plan_at(candidate)
        except (UnreachableGoalError, InfeasibleStartError) as err:  # that time's goal
            self.first_error = self.first_error or err
            return None
        self.planning_s += outcome.summary.planning_time_s
        self.last = outcome
        return outcome if outcome.summary.success else None


def plan_in_window(scenario: Scenario, plan_at: Callable[[Scenario], PlanOutcome]
                   ) -> PlanOutcome:
    """The earliest capture time in the window that plans (module docstring), planned.

    ``plan_at`` plans a scenario with a ``capture_time``. When no time plans, the last
    plan's failed outcome is returned (or, if no time's goal could be set up, the earliest's
    error is raised). The outcome's scenario holds the chosen ``capture_time``; its capture
    block lists the window and the times tried, in order.
    """
    window = scenario.capture_window_s
    assert window is not None
    search = _Search(scenario, plan_at)
    times = capture_times(window)
    found, first = None, 0
    while found is None and first < times.size:
        found = search.succeeds(float(times[first]))
        first += 1
    if found is not None and first > 1:  # between the time that planned and the one before
        lo, hi = float(times[first - 2]), float(times[first - 1])
        for _ in range(CAPTURE_REFINEMENTS):
            mid = 0.5 * (lo + hi)
            earlier = search.succeeds(mid)
            if earlier is not None:
                found, hi = earlier, mid
            else:
                lo = mid
    outcome = found or search.last
    if outcome is None:
        assert search.first_error is not None
        raise type(search.first_error)(
            f"[goal] capture_window: no capture time in {list(window)} s can be planned; at "
            f"{search.tried[0]:g} s: {search.first_error}")
    report = outcome.summary.capture
    assert report is not None
    summary = replace(outcome.summary, planning_time_s=search.planning_s,
                      capture=replace(report, window_s=window, tried_s=tuple(search.tried)))
    return replace(outcome, summary=summary)
