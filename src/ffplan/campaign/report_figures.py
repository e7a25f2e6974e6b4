"""The figures of a campaign report, written into DIR/figures/ (matplotlib, when installed).

* Figs 14–15 (``fig14.png``, ``fig15.png``) from every bi-RRT run;
* Figs 16–18 (``fig16_joints.png``, ``fig17_end_effector.png``, ``fig18_path_attitude.png``)
  when the grid varies the satellite's mass or inertia: one bi-RRT run per mass/inertia value,
  the first seed (and the first value of any other grid key) among the finished runs;
* ``planners.png``: success rate and planning time per planner configuration (with its table).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ffplan.campaign.planner_stats import planner_configs, planner_table
from ffplan.campaign.results import RunRecord
from ffplan.campaign.spec import CampaignSpec
from ffplan.campaign.store import CampaignStore
from ffplan.campaign.tables import Table, figure_points
from ffplan.errors import FfplanError
from ffplan.planning.registry import traits

#: grid keys that change the satellite (Table V, Figs. 16–18); ``robot.<key>`` counts too
MASS_KEYS = ("base_mass_scale", "base_mass", "base_inertia")


@dataclass(frozen=True)
class FigureSet:
    """The figures of one report section.

    Attributes:
        title: section heading (``Figs 14–15``).
        paths: PNG files (in DIR/figures/); empty when the figures could not be drawn.
        note: a caption, or why there are no figures.
        runs: run ids the figures draw, when they draw a few runs (Figs. 16–18).
        table: a table shown above the figures, or None.
    """

    title: str
    paths: list[Path]
    note: str = ""
    runs: list[str] = field(default_factory=list)
    table: Table | None = None


def mass_keys(spec: CampaignSpec) -> list[str]:
    """The campaign's grid keys that change the satellite's mass or inertia."""
    return [k for k in spec.grid if k.removeprefix("robot.") in MASS_KEYS]


def mass_case_records(spec: CampaignSpec, records: Sequence[RunRecord]) -> list[RunRecord]:
    """One finished bi-RRT run per satellite mass/inertia of the grid (Figs. 16–18).

    Per case, the run with the seed and other grid values of the first finished bi-RRT run,
    else the case's first finished run. Empty when the grid does not vary the satellite.
    """
    keys = mass_keys(spec)
    runs = [r for r in records if traits(r.spec.planner).connects]
    if not keys or not runs:
        return []

    def rest(r: RunRecord) -> str:
        return repr((r.spec.seed, [(k, v) for k, v in r.spec.grid.items() if k not in keys]))

    wanted = rest(runs[0])
    cases: dict[str, RunRecord] = {}
    for r in runs:
        case = repr([r.spec.grid[k] for k in keys])
        if case not in cases or (rest(r) == wanted and rest(cases[case]) != wanted):
            cases[case] = r
    return list(cases.values())


def write_report_figures(spec: CampaignSpec, store: CampaignStore,
                         records: Sequence[RunRecord]) -> list[FigureSet]:
    """Draw the report's figures into DIR/figures/; the sections for report.md / .html.

    The sections: the planners (their table, and the plot), Figs 14–15, and Figs 16–18 when
    the grid varies the satellite. Without matplotlib the sections say so.
    """
    configs = planner_configs(records)
    planners = FigureSet("Planners — success rate and planning time", [],
                         "Success rate (within the scenario's tolerances) and planning-time box "
                         "plots per planner and grid point, as Planner Arena shows them; the "
                         "points are the runs.", table=planner_table(configs))
    try:
        from ffplan.viz.campaign_figures import write_campaign_figures
        from ffplan.viz.fig_cases import write_case_figures
        from ffplan.viz.planner_figures import planner_figure
        from ffplan.viz.plotting import write_pngs
    except ImportError as err:
        return [FigureSet(planners.title, [], planners.note, table=planners.table),
                FigureSet("Figures", [], f"Figures skipped: {err} (pip install 'ffplan[viz]').")]
    outdir = store.root / "figures"
    sets = [planners]
    if configs:
        planners.paths.extend(write_pngs({"planners": planner_figure(configs)}, outdir))
    points = figure_points(records)
    if points:
        sets.append(FigureSet("Figs 14–15", write_campaign_figures(points, outdir),
                              "Fig. 14: n_AB against d_AB (left), attitude error against "
                              "end-effector error (right). Fig. 15: end-effector error (left) "
                              "and attitude error (right) against d_AB."))
    else:
        sets.append(FigureSet("Figs 14–15", [], "No bi-directional RRT runs: no figures."))
    if mass_keys(spec):
        sets.append(_case_figures(spec, store, records, write_case_figures))
    return sets


def _case_figures(spec: CampaignSpec, store: CampaignStore, records: Sequence[RunRecord],
                  write: Callable[[list[Path], Path], list[Path]]) -> FigureSet:
    cases = mass_case_records(spec, records)
    ids = [r.spec.run_id for r in cases]
    if not cases:
        return FigureSet("Figs 16–18", [], "No finished bi-directional RRT runs: no Figs. 16–18.")
    note = ("Figs. 16–18: joints, end effector, path and satellite orientation of one bi-RRT "
            f"run per satellite mass and inertia ({', '.join(mass_keys(spec))}).")
    try:
        paths = write([store.run_dir(i) for i in ids], store.root / "figures")
    except FfplanError as err:
        return FigureSet("Figs 16–18", [], f"Figs. 16–18 skipped: {err}", ids)
    return FigureSet("Figs 16–18", paths, note, ids)
