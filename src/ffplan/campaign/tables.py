"""The paper's Tables III–V and the list of runs, from a campaign's finished runs.

* Table III — final end-effector position and satellite attitude per method (all planners of
  the campaign side by side; means over the runs of each planner).
* Table IV — bi-RRT runs per n_vertices: min / max / average of n_AB, d_AB and both errors.
* Table V — bi-RRT runs per base mass/inertia scale (when ``base_mass_scale`` is in the grid).

When the summaries carry the errors before the exact-arrival correction
(``uncorrected_end_effector_error_m``, ``uncorrected_base_attitude_error_deg``), the tables show
corrected and uncorrected errors side by side. Each table is a ``Table``: report.md renders it
as Markdown, report.html as HTML.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ffplan.bases import PLANAR, base_kind
from ffplan.campaign.results import RunRecord
from ffplan.campaign.spec import CampaignSpec
from ffplan.planning.registry import traits
from ffplan.run.summary import RunSummary

PLANNER_TITLES = {
    "birrt": "Bi-directional RRT",
    "rrt": "Basic RRT (one-directional)",
    "apf": "APF",
}
_UNCORR_EE = "uncorrected_end_effector_error_m"
_UNCORR_ATT = "uncorrected_base_attitude_error_deg"

Getter = Callable[[RunSummary], float | None]


def as_float(value: Any) -> float | None:
    """A summary value as a float; None for missing, boolean, non-numeric or NaN values."""
    if value is None or isinstance(value, bool):
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return None if math.isnan(x) else x


def _key(name: str) -> Getter:
    return lambda s: as_float(s.get(name))


def _index(name: str, i: int, scale: float = 1.0) -> Getter:
    def get(s: RunSummary) -> float | None:
        v = s.get(name)
        if not isinstance(v, list) or len(v) <= i:
            return None
        x = as_float(v[i])
        return None if x is None else x * scale

    return get


def _values(records: Sequence[RunRecord], get: Getter) -> list[float]:
    return [x for x in (get(r.summary) for r in records) if x is not None]


def fmt_value(x: float | None, digits: int) -> str:
    """A table cell: ``–`` for None, thousands separators for counts, e-notation when tiny."""
    if x is None:
        return "–"
    if digits == 0:
        return f"{x:,.0f}"
    if x != 0.0 and abs(x) < 10.0 ** (1 - digits):
        return f"{x:.2e}"  # e.g. an error the exact-arrival correction took to ~1e-9
    return f"{x:.{digits}f}"


def mean(xs: list[float]) -> float | None:
    """The mean, None for no values."""
    return sum(xs) / len(xs) if xs else None


@dataclass(frozen=True)
class Table:
    """A report table: rendered as Markdown in report.md and as HTML in report.html.

    Attributes:
        title: the heading (``Table IV — ...``).
        header: column names.
        rows: cell texts, one list per row.
        note: a sentence under the table, or "".
    """

    title: str
    header: list[str]
    rows: list[list[str]]
    note: str = ""

    def markdown(self) -> str:
        """The table as a Markdown section (heading, pipe table, note)."""
        return f"## {self.title}\n\n{self.markdown_body()}"

    def markdown_body(self) -> str:
        """The pipe table and its note, without the heading."""
        lines = ["| " + " | ".join(self.header) + " |",
                 "|" + "|".join("---" for _ in self.header) + "|"]
        lines += ["| " + " | ".join(r) + " |" for r in self.rows]
        return "\n".join(lines) + (f"\n\n{self.note}" if self.note else "")


def _has(records: Sequence[RunRecord], key: str) -> bool:
    return any(as_float(r.summary.get(key)) is not None for r in records)


def _ee_error_rows(records: Sequence[RunRecord]) -> list[tuple[str, Getter, int]]:
    rows: list[tuple[str, Getter, int]] = [
        ("End-effector position error (m)", _key("final_end_effector_error_m"), 5)]
    if _has(records, _UNCORR_EE):
        rows.append(("End-effector position error, uncorrected (m)", _key(_UNCORR_EE), 5))
    return rows


def _att_error_rows(records: Sequence[RunRecord]) -> list[tuple[str, Getter, int]]:
    rows: list[tuple[str, Getter, int]] = [
        ("Chaser satellite orientation error (°)", _key("final_base_attitude_error_deg"), 4)]
    if _has(records, _UNCORR_ATT):
        rows.append(("Chaser satellite orientation error, uncorrected (°)", _key(_UNCORR_ATT), 4))
    return rows


def _pose_rows(records: Sequence[RunRecord]) -> list[tuple[str, Getter, int]]:
    """Final end-effector position and its error, final attitude and its error (deg)."""
    # the widest kind of the records: a table of planar and 3D runs shows every axis
    io = max((base_kind(r.summary.base) for r in records), key=lambda k: k.workspace_dim,
             default=PLANAR).io
    rows: list[tuple[str, Getter, int]] = [
        (f"End-effector position {axis.upper()} (m)", _index("final_end_effector", i), 4)
        for i, axis in enumerate(io.axis_names)]
    rows += _ee_error_rows(records)
    deg = 180.0 / math.pi
    rows += [(f"Chaser satellite {name} (°)", _index("final_base_attitude", i, deg), 4)
             for i, name in enumerate(io.attitude_labels)]
    return rows + _att_error_rows(records)


def _count_row(groups: Sequence[Sequence[RunRecord]]) -> list[str]:
    cells = []
    for g in groups:
        ok = sum(1 for r in g if r.summary.success)
        cells.append(f"{len(g)} ({ok})")
    return ["Runs (within tolerance)", *cells]


def table_iii(records: Sequence[RunRecord], planners: Sequence[str]) -> Table | None:
    """Table III: every planner side by side (means over its runs)."""
    groups = [[r for r in records if r.spec.planner == p] for p in planners]
    keep = [(p, g) for p, g in zip(planners, groups, strict=True) if g]
    if not keep:
        return None
    header = ["Parameter", *(PLANNER_TITLES.get(p, p) for p, _ in keep)]
    rows = [_count_row([g for _, g in keep])]
    extra: list[tuple[str, Getter, int]] = [
        ("d_AB (eq. 21; RRT: end-effector distance of the chosen vertex)", _key("d_ab"), 5),
        ("n_AB", _key("n_ab"), 0),
        ("Max. joint torque (N·m)", _key("max_abs_torque_nm"), 2),
        ("Planning time (s)", _key("planning_time_s"), 1),
    ]
    for label, get, digits in [*_pose_rows(records), *extra]:
        rows.append([label, *(fmt_value(mean(_values(g, get)), digits) for _, g in keep)])
    multi = any(len(g) > 1 for _, g in keep)
    return Table("Table III — final end-effector position and chaser satellite orientation",
                 header, rows, "Values are means over each planner's runs." if multi else "")


def table_iv(records: Sequence[RunRecord]) -> Table | None:
    """Table IV: bi-RRT runs per n_vertices, min / max / average."""
    runs = [r for r in records if traits(r.spec.planner).connects]
    sizes = sorted({int(v) for v in _values(runs, _key("n_vertices"))})
    if not runs or not sizes:
        return None
    groups = [[r for r in runs if as_float(r.summary.n_vertices) == n] for n in sizes]
    header = ["Quantity", "", *(f"{n:,}" for n in sizes)]
    rows = [["Runs (within tolerance)", "", *_count_row(groups)[1:]]]
    quantities: list[tuple[str, Getter, int]] = [
        ("Number of vertices for which d_AB is obtained (n_AB)", _key("n_ab"), 0),
        ("The closest distance between the two trees, d_AB", _key("d_ab"), 4),
    ]
    quantities += _att_error_rows(runs) + _ee_error_rows(runs)
    for label, get, digits in quantities:
        stats = [_values(g, get) for g in groups]
        rows.append([label, "Min", *(fmt_value(min(x) if x else None, digits) for x in stats)])
        rows.append(["", "Max", *(fmt_value(max(x) if x else None, digits) for x in stats)])
        rows.append(["", "Average", *(fmt_value(mean(x), digits) for x in stats)])
    rows.append(["Planning time (s)", "Average",
                 *(fmt_value(mean(_values(g, _key("planning_time_s"))), 1) for g in groups)])
    return Table("Table IV — bi-directional RRT per number of tree vertices", header, rows)


def _scale_title(scale: float) -> str:
    names = {0.5: "Reduced", 1.0: "Nominal", 1.5: "Increased"}
    name = names.get(scale)
    base = f"{scale:g}·m_s, {scale:g}·I_s"
    return f"{name} mass and inertia ({base})" if name else base


def table_v(records: Sequence[RunRecord], spec: CampaignSpec) -> Table | None:
    """Table V: bi-RRT runs per base mass/inertia scale (needs base_mass_scale in the grid)."""
    if "base_mass_scale" not in spec.grid:
        return None
    runs = [r for r in records if traits(r.spec.planner).connects]
    scales = [float(s) for s in spec.grid["base_mass_scale"]]
    groups = [[r for r in runs if float(r.grid_value("base_mass_scale")) == s] for s in scales]
    if not any(groups):
        return None
    header = ["Parameter", *(_scale_title(s) for s in scales)]
    rows = [_count_row(groups)]
    extra: list[tuple[str, Getter, int]] = [("d_AB", _key("d_ab"), 5), ("n_AB", _key("n_ab"), 0)]
    for label, get, digits in [*_pose_rows(runs), *extra]:
        rows.append([label, *(fmt_value(mean(_values(g, get)), digits) for g in groups)])
    multi = any(len(g) > 1 for g in groups)
    return Table("Table V — bi-directional RRT for different satellite mass and inertia",
                 header, rows, "Values are means over the seeds of each column." if multi else "")


def runs_table(records: Sequence[RunRecord]) -> Table:
    """Every finished run, one line each."""
    uncorr = _has(records, _UNCORR_EE)
    header = ["Run", "Within tolerance", "d_AB", "n_AB", "EE error (m)", "Attitude error (°)"]
    if uncorr:
        header += ["EE error, uncorrected (m)", "Attitude error, uncorrected (°)"]
    header += ["Planning (s)", "Total (s)"]
    rows = []
    for r in records:
        cells = [("d_ab", 5), ("n_ab", 0), ("final_end_effector_error_m", 5),
                 ("final_base_attitude_error_deg", 4)]
        if uncorr:
            cells += [(_UNCORR_EE, 5), (_UNCORR_ATT, 4)]
        cells += [("planning_time_s", 1), ("total_time_s", 1)]
        row = [r.spec.run_id, "yes" if r.summary.success else "no",
               *(fmt_value(as_float(r.summary.get(k)), digits) for k, digits in cells)]
        rows.append(row)
    return Table("All runs", header, rows)


def paper_tables(spec: CampaignSpec, records: Sequence[RunRecord]) -> list[Table]:
    """Tables III–V, those the campaign has runs for."""
    tables = (table_iii(records, spec.planners), table_iv(records), table_v(records, spec))
    return [t for t in tables if t is not None]


def figure_points(records: Sequence[RunRecord]) -> list[dict[str, float]]:
    """The bi-RRT runs as plain points for Figs 14–15."""
    out = []
    for r in records:
        if not traits(r.spec.planner).connects:
            continue
        s = r.summary
        point = {k: as_float(s.get(k)) for k in ("n_vertices", "d_ab", "n_ab",
                                             "final_end_effector_error_m",
                                             "final_base_attitude_error_deg", _UNCORR_EE,
                                             _UNCORR_ATT)}
        if point["d_ab"] is not None:
            out.append({k: v for k, v in point.items() if v is not None})
    return out
