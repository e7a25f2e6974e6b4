"""DIR/report.md and DIR/report.html, rewritten from a campaign's finished runs.

* the paper's Tables III–V (``ffplan.campaign.tables``) and per-planner success rates and
  planning times (``ffplan.campaign.planner_stats``);
* Figs 14–15 (n_AB against d_AB, attitude error against end-effector error, both errors against
  d_AB), Figs 16–18 when the grid varies the satellite's mass or inertia, and the planners'
  success rates and planning-time box plots: PNG in DIR/figures/ (when matplotlib is
  installed; ``ffplan.campaign.report_figures``);
* report.html (``ffplan.campaign.report_html``): the same in one self-contained page, with a
  link to every run directory and its replay.html.
"""

from __future__ import annotations

import platform
from collections.abc import Sequence
from pathlib import Path

from ffplan.campaign.report_figures import FigureSet, write_report_figures
from ffplan.campaign.results import RunRecord, collect, results_csv
from ffplan.campaign.spec import CampaignSpec
from ffplan.campaign.store import CampaignStore
from ffplan.campaign.tables import as_float, paper_tables, runs_table


def overview(spec: CampaignSpec, records: Sequence[RunRecord], errors: dict[str, str]) -> str:
    """The report's first paragraph (Markdown: paths in backticks)."""
    total_s = sum(as_float(r.summary.total_time_s) or 0.0 for r in records)
    return (
        f"Campaign file `{spec.path}`, scenario `{spec.scenario_path}`. "
        f"{len(records)} of {len(spec.runs)} runs finished"
        f"{f', {len(errors)} failed' if errors else ''}; "
        f"{total_s / 60.0:.1f} min of run time on {platform.node()}. "
        f"Planners: {', '.join(spec.planners)}; seeds: {', '.join(map(str, spec.seeds))}"
        + (f"; grid: {', '.join(f'{k} = {v}' for k, v in spec.grid.items())}" if spec.grid
           else "")
        + (f"; overrides: {', '.join(f'{k} = {v}' for k, v in spec.overrides.items())}"
           if spec.overrides else "") + ".")


def render_report(spec: CampaignSpec, records: Sequence[RunRecord], errors: dict[str, str],
                  figures: Sequence[FigureSet]) -> str:
    """report.md as text."""
    parts = [f"# Campaign {spec.name}", overview(spec, records, errors)]
    parts += [t.markdown() for t in paper_tables(spec, records)]
    for fs in figures:
        runs = f" Runs: {', '.join(f'`{r}`' for r in fs.runs)}." if fs.runs else ""
        table = [fs.table.markdown_body()] if fs.table is not None else []
        parts.append("\n\n".join([f"## {fs.title}", fs.note + runs, *table,
                                   *(f"![{f.stem}](figures/{f.name})" for f in fs.paths)]))
    parts.append(runs_table(records).markdown())
    if errors:
        parts.append("## Failed runs (retried on the next start)\n\n" + "\n".join(
            f"- `{rid}`: {msg.splitlines()[0]}" for rid, msg in errors.items()))
    return "\n\n".join(parts) + "\n"


def write_reports(spec: CampaignSpec, store: CampaignStore,
                  ompl_log: Path | None = None) -> list[Path]:
    """Rewrite results.csv, the figures, report.md and report.html (and an OMPL log if asked)."""
    from ffplan.campaign.report_html import render_html

    records = collect(spec, store)
    errors = store.errors()
    written = [store.write_text("results.csv", results_csv(records))]
    figures = write_report_figures(spec, store, records)
    written += [p for fs in figures for p in fs.paths]
    written.append(store.write_text("report.md", render_report(spec, records, errors, figures)))
    written.append(store.write_text("report.html",
                                    render_html(spec, store, records, errors, figures)))
    if ompl_log is not None:
        from ffplan.campaign.ompl_log import write_ompl_log

        written.append(write_ompl_log(spec, records, ompl_log))
    return written
