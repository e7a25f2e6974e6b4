"""DIR/results.csv: one row per finished run, summary.json flattened, plus the grid values.

Flattening: nested tables become dotted columns (``timings_s.dynamics``, ``versions.pin``);
position-like lists get x/y/z suffixes (``final_end_effector_x``); other number lists get 1-based
suffixes (``final_base_attitude_1``, ``tree_sizes_1``); lists of strings are joined with ``;``;
null stays empty. The first columns are ``run_id``, ``planner``, ``seed`` and ``grid.<key>``.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from typing import Any

from ffplan.campaign.spec import CampaignSpec, RunSpec
from ffplan.campaign.store import CampaignStore
from ffplan.run.summary import RunSummary

_XYZ = ("final_end_effector", "goal_end_effector", "system_com")


@dataclass(frozen=True)
class RunRecord:
    """A finished run: its spec and its summary."""

    spec: RunSpec
    summary: RunSummary

    def grid_value(self, key: str, default: Any = None) -> Any:
        """The run's value of a grid key (or ``default`` when the key is not in the grid)."""
        return self.spec.grid.get(key, default)


def collect(spec: CampaignSpec, store: CampaignStore) -> list[RunRecord]:
    """Finished runs of the campaign, in the campaign's order."""
    return [RunRecord(r, store.summary(r.run_id)) for r in spec.runs
            if store.is_finished(r.run_id)]


def flatten(summary: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """One level of columns from a nested summary (see the module docstring)."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, f"{name}."))
        elif isinstance(value, list):
            if all(isinstance(v, str) for v in value):
                out[name] = ";".join(value)
            elif all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
                labels = ("x", "y", "z") if key in _XYZ and len(value) <= 3 else None
                for i, v in enumerate(value):
                    out[f"{name}_{labels[i] if labels else i + 1}"] = v
            else:
                out[name] = repr(value)
        else:
            out[name] = value
    return out


def results_rows(records: list[RunRecord]) -> tuple[list[str], list[dict[str, Any]]]:
    """Column names (in order of first appearance) and rows."""
    columns: dict[str, None] = {"run_id": None, "planner": None, "seed": None}
    rows = []
    for rec in records:
        row: dict[str, Any] = {"run_id": rec.spec.run_id, "planner": rec.spec.planner,
                               "seed": rec.spec.seed}
        for key, value in rec.spec.grid.items():
            row[f"grid.{key}"] = ";".join(map(str, value)) if isinstance(value, list) else value
        for key, value in flatten(rec.summary.to_json()).items():
            row.setdefault(key, value)
        for key in row:
            columns.setdefault(key, None)
        rows.append(row)
    return list(columns), rows


def results_csv(records: list[RunRecord]) -> str:
    """results.csv as text."""
    columns, rows = results_rows(records)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if v is None else v) for k, v in row.items()})
    return buf.getvalue()
