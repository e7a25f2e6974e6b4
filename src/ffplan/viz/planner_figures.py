"""Planner Arena's two plots of a campaign: success rate (bars) and planning time (box plots).

Planner Arena (OMPL's benchmark browser) draws a boolean attribute such as *solved* as the
percentage of runs per planner and a real-valued one such as *time* as one box plot per
planner; here with one row per planner configuration (planner × grid point), each planner in
its own colour, and the runs drawn as points over the boxes (campaigns often have few seeds).
"""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ffplan.viz.plotting import RUN_COLORS, new_figure

#: a log time axis when the times span more than this factor
_LOG_SPAN = 30.0
#: horizontal boxes: ``orientation`` since matplotlib 3.10, ``vert`` before (deprecated since)
_HORIZONTAL: dict[str, Any] = (
    {"orientation": "horizontal"} if "orientation" in inspect.signature(Axes.boxplot).parameters
    else {"vert": False})


class PlannerRuns(Protocol):
    """What the plots need of one planner configuration (``campaign.PlannerConfig`` has it).

    Attributes:
        label: the row label (``birrt, n_vertices = 10000``).
        planner: the planner name (one colour per planner).
        successes: within tolerance, per run.
        planning_times_s: planning time per run (s).
    """

    @property
    def label(self) -> str: ...  # noqa: D102
    @property
    def planner(self) -> str: ...  # noqa: D102
    @property
    def successes(self) -> list[bool]: ...  # noqa: D102
    @property
    def planning_times_s(self) -> list[float]: ...  # noqa: D102


def planner_figure(configs: Sequence[PlannerRuns]) -> Figure:
    """Success rate (left) and planning-time box plots (right), one row per configuration."""
    planners = list(dict.fromkeys(c.planner for c in configs))
    colors = [RUN_COLORS[planners.index(c.planner) % len(RUN_COLORS)] for c in configs]
    n = len(configs)
    width = 4.0 + 0.06 * max((len(c.label) for c in configs), default=10)
    fig = new_figure(min(max(width + 6.0, 10.0), 16.0), 1.2 + 0.42 * max(n, 2))
    left, right = fig.subplots(1, 2, sharey=True, width_ratios=(1.0, 1.6))
    y = np.arange(n)[::-1]  # the first configuration on top
    rates = [100.0 * sum(c.successes) / max(len(c.successes), 1) for c in configs]
    left.barh(y, rates, color=colors, height=0.6)
    for yi, rate, c in zip(y, rates, configs, strict=True):
        inside = rate > 70.0
        left.text(rate - 2.0 if inside else rate + 2.0, yi,
                  f"{sum(c.successes)}/{len(c.successes)}", va="center",
                  ha="right" if inside else "left", fontsize="small",
                  color="white" if inside else "black")
    left.set_xlim(0.0, 100.0)
    left.set_yticks(y, [c.label for c in configs])
    left.set_xlabel("solved: within tolerance (%)")
    left.set_title("success rate", fontsize="medium")
    left.grid(True, axis="x", alpha=0.3)

    times = [np.asarray(c.planning_times_s, dtype=float) for c in configs]
    drawn = [k for k, t in enumerate(times) if t.size]
    if drawn:
        boxes = right.boxplot([times[k] for k in drawn], positions=y[drawn], widths=0.5,
                              patch_artist=True, showfliers=False, manage_ticks=False,
                              medianprops={"color": "black"}, **_HORIZONTAL)
        for patch, k in zip(boxes["boxes"], drawn, strict=True):
            patch.set_facecolor(colors[k])
            patch.set_alpha(0.45)
        rng = np.random.default_rng(0)  # jitter of the points only
        for k in drawn:
            spread = 0.15 if times[k].size > 1 else 0.0
            jitter = rng.uniform(-spread, spread, times[k].size)
            right.scatter(times[k], y[k] + jitter, s=12, color=colors[k], zorder=3)
        values = np.concatenate([times[k] for k in drawn])
        if values.min() > 0.0 and values.max() > _LOG_SPAN * values.min():
            right.set_xscale("log")
    right.set_xlabel("planning time (s)")
    right.set_title("planning time", fontsize="medium")
    right.grid(True, axis="x", alpha=0.3)
    fig.suptitle("Planners: success rate and planning time")
    return fig
