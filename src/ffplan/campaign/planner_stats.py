"""Per-planner success rates and planning times of a campaign, as Planner Arena shows them.

A planner configuration is a planner at one grid point (the seeds are its runs), the grouping
of the OMPL benchmark log. Its success is "within the scenario's tolerances" (``success`` in
summary.json); its time is the planning time.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import dataclass

from ffplan.campaign.results import RunRecord
from ffplan.campaign.tables import Table, as_float, fmt_value


@dataclass(frozen=True)
class PlannerConfig:
    """One planner at one grid point and its finished runs.

    Attributes:
        label: ``birrt`` or ``birrt, n_vertices = 10000`` (the grid values, if any).
        planner: the planner name.
        runs: its finished runs, in campaign order.
    """

    label: str
    planner: str
    runs: list[RunRecord]

    @property
    def successes(self) -> list[bool]:
        """Within tolerance, per run."""
        return [r.summary.success for r in self.runs]

    @property
    def planning_times_s(self) -> list[float]:
        """Planning time per run (s), runs without one left out."""
        times = (as_float(r.summary.planning_time_s) for r in self.runs)
        return [t for t in times if t is not None]


def planner_configs(records: Sequence[RunRecord]) -> list[PlannerConfig]:
    """The finished runs grouped by planner and grid point, in campaign order."""
    groups: dict[str, PlannerConfig] = {}
    for rec in records:
        label = ", ".join([rec.spec.planner, *(f"{k} = {v}" for k, v in rec.spec.grid.items())])
        groups.setdefault(label, PlannerConfig(label, rec.spec.planner, [])).runs.append(rec)
    return list(groups.values())


def planner_table(configs: Sequence[PlannerConfig]) -> Table:
    """Runs, successes, success rate and the planning-time distribution per configuration."""
    header = ["Planner", "Runs", "Within tolerance", "Success rate",
              "Planning time (s): median", "min", "max"]
    rows = []
    for c in configs:
        ok, times = c.successes, c.planning_times_s
        rows.append([c.label, str(len(ok)), str(sum(ok)), f"{100.0 * sum(ok) / len(ok):.0f} %",
                     fmt_value(statistics.median(times) if times else None, 2),
                     fmt_value(min(times, default=None), 2),
                     fmt_value(max(times, default=None), 2)])
    return Table("Planners — success rate and planning time", header, rows,
                 "One row per planner and grid point; the seeds are its runs.")
