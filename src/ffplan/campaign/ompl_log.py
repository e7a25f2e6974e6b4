"""A campaign's runs as an OMPL benchmark log, for ``ompl_benchmark_statistics`` / Planner Arena.

The file follows the log grammar of OMPL's benchmarking docs ("The benchmark logfile
format"): one experiment (the campaign), one planner configuration per planner × grid point
(named ``ffplan_<planner>[_<key>_<value>...]``, its scenario settings as common properties), one
run line per seed. Standard columns: ``time`` (planning time), ``solved`` (within the
scenario's tolerances), ``approximate solution`` (finished but outside them), ``solution
difference`` (end-effector error), ``graph states``; ffplan's own columns follow (d_AB, n_AB,
errors, torque, durations). Convert and browse with::

    ompl_benchmark_statistics campaign.log -d campaign.db   # then upload campaign.db
"""

from __future__ import annotations

import json
import os
import platform
import re
import time
from pathlib import Path
from typing import Any

from ffplan.campaign.results import RunRecord
from ffplan.campaign.spec import CampaignSpec
from ffplan.run.owned import write_atomic

# (property name, type, summary getter); names use letters, digits, spaces and underscores only
# because the converter turns them into SQL column names
_PROPERTIES: list[tuple[str, str, Any]] = [
    ("time", "REAL", lambda s: s.planning_time_s),
    ("memory", "REAL", lambda s: None),
    ("solved", "BOOLEAN", lambda s: bool(s.success)),
    ("approximate solution", "BOOLEAN", lambda s: not s.success),
    ("solution difference", "REAL", lambda s: s.final_end_effector_error_m),
    ("graph states", "INTEGER", lambda s: sum(s.tree_sizes or [0])),
    ("seed", "INTEGER", lambda s: s.seed),
    ("d_AB", "REAL", lambda s: s.d_ab),
    ("n_AB", "INTEGER", lambda s: s.n_ab),
    ("end effector error m", "REAL", lambda s: s.final_end_effector_error_m),
    ("attitude error deg", "REAL", lambda s: s.final_base_attitude_error_deg),
    ("uncorrected end effector error m", "REAL",
     lambda s: s.uncorrected_end_effector_error_m),
    ("uncorrected attitude error deg", "REAL",
     lambda s: s.uncorrected_base_attitude_error_deg),
    ("collision free", "BOOLEAN", lambda s: s.collision_free),
    ("max abs torque Nm", "REAL", lambda s: s.max_abs_torque_nm),
    ("trajectory duration s", "REAL", lambda s: s.duration_s),
    ("total time", "REAL", lambda s: s.total_time_s),
]


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _config_name(record: RunRecord) -> str:
    parts = ["ffplan", record.spec.planner]
    for key, value in record.spec.grid.items():
        parts += [key, str(value)]
    return re.sub(r"[^A-Za-z0-9_]", "_", "_".join(parts))


def ompl_log_text(spec: CampaignSpec, records: list[RunRecord]) -> str:
    """The log file as text."""
    from ffplan.versions import versions

    configs: dict[str, list[RunRecord]] = {}
    for rec in records:
        configs.setdefault(_config_name(rec), []).append(rec)
    version = versions().get("ffplan", "0")
    times = [r.summary.planning_time_s for r in records]
    total = sum(r.summary.total_time_s for r in records)
    experiment = re.sub(r"\s+", "_", spec.name)
    lines = [
        f"ffplan version {version}",
        f"Experiment {experiment}",
        f"Running on {platform.node() or 'localhost'}",
        f"Starting at {time.strftime('%Y-%m-%d %H:%M:%S')}",
        "<<<|",
        f"campaign = {spec.path}",
        f"scenario = {spec.scenario_path}",
        f"planners = {', '.join(spec.planners)}",
        f"seeds = {', '.join(map(str, spec.seeds))}",
        f"grid = {json.dumps(spec.grid)}",
        f"overrides = {json.dumps(spec.overrides)}",
        "|>>>",
        "<<<|",
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "|>>>",
        f"{spec.seeds[0]} is the random seed",
        f"{max(times, default=0.0):.3f} seconds per run",
        "0 MB per run",
        f"{max((len(v) for v in configs.values()), default=0)} runs per planner",
        f"{total:.3f} seconds spent to collect the data",
        "0 enum types",
        f"{len(configs)} planners",
    ]
    for name, recs in configs.items():
        planner = recs[0].spec.scenario_raw.get("planner", {})
        settings = [f"{k} = {v}" for k, v in sorted(planner.items()) if k != "seed"]
        settings += [f"grid {k} = {v}" for k, v in recs[0].spec.grid.items()]
        lines += [name, f"{len(settings)} common properties", *settings,
                  f"{len(_PROPERTIES)} properties for each run",
                  *(f"{p} {t}" for p, t, _ in _PROPERTIES),
                  f"{len(recs)} runs"]
        for rec in recs:
            lines.append("".join(f"{_cell(get(rec.summary))}; " for _, _, get in _PROPERTIES))
        lines.append(".")
    return "\n".join(lines) + "\n"


def write_ompl_log(spec: CampaignSpec, records: list[RunRecord], path: Path) -> Path:
    """Write the log file (atomically) and return its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_atomic(path, ompl_log_text(spec, records).encode())
