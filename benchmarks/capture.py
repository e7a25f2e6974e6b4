"""The capture suite: every tumbling-target task × seeds, planned and verified by simulation.

    python benchmarks/capture.py                    # models/scenarios/capture/*.toml, 3 seeds
    python benchmarks/capture.py --seeds 1 models/scenarios/capture/ur5_tumble.toml

Each run is planned in this process (``ffplan.run.plan.plan``), written as a run directory and
checked by ``ffplan verify`` with the forward simulation (the plan's torques under PD
tracking, the target propagated by ``ffplan.target``): the capture's relative position,
velocity and angular velocity at t_c and the smallest distance to the moving obstacles come
from that simulation. A run succeeds when the plan says so *and* the verification is within
every tolerance. "plan" is the summary's ``planning_time_s`` (the optimiser, seeds included);
the first run pays numba's compilation (its row says so). Prints a table, the median planning
time and the machine's load, and writes benchmarks/results/capture.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def run_one(scenario: Path, seed: int) -> dict[str, Any]:
    """Plan, write and verify one task at one seed."""
    from ffplan.errors import FfplanError
    from ffplan.run.plan import plan
    from ffplan.run.rundir import write_run
    from ffplan.run.verify import verify_run
    from ffplan.scenario import load_scenario

    t0 = time.perf_counter()
    row: dict[str, Any] = {"task": scenario.stem, "seed": seed}
    try:
        out = plan(load_scenario(scenario).with_overrides(seed=seed), n_threads=1)
        with tempfile.TemporaryDirectory() as tmp:
            v = verify_run(write_run(out, Path(tmp) / "run"), forward=True)
    except FfplanError as err:
        row.update(success=False, reason=f"{type(err).__name__}: {err}",
                   time_s=time.perf_counter() - t0)
        return row
    s, r = out.summary, v.report
    row.update(
        success=bool(s.success and v.ok), reason=s.reason, time_s=time.perf_counter() - t0,
        planning_time_s=s.planning_time_s, seed_path=s.steering.seed if s.steering else None,
        t_c_s=s.capture.t_c_s if s.capture else None,
        relative_position_m=r.get("capture_relative_position_m"),
        relative_velocity_m_s=r.get("capture_relative_velocity_m_s"),
        relative_angular_velocity_deg_s=r.get("capture_relative_angular_velocity_deg_s"),
        min_distance_moving_m=r.get("min_distance_moving_obstacles_m"),
        attitude_error_deg=r.get("forward_base_attitude_error_deg"),
        collision_free=r.get("collision_free"))
    return row


def _fmt(x: Any, spec: str) -> str:
    return "–" if x is None else format(x, spec)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenarios", nargs="*", type=Path)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "capture.json")
    a = ap.parse_args(argv)
    paths = a.scenarios or sorted((ROOT / "models" / "scenarios" / "capture").glob("*.toml"))
    rows = []
    for k, path in enumerate(paths):
        for seed in range(1, a.seeds + 1):
            row = run_one(path, seed)
            row["first"] = k == 0 and seed == 1
            rows.append(row)
            print(f"{row['task']:>14} seed {seed}: success={row['success']} "
                  f"plan={_fmt(row.get('planning_time_s'), '.2f')} s "
                  f"|Δp|={_fmt(row.get('relative_position_m'), '.2e')} m "
                  f"|Δv|={_fmt(row.get('relative_velocity_m_s'), '.2e')} m/s "
                  f"|Δω|={_fmt(row.get('relative_angular_velocity_deg_s'), '.2e')} deg/s "
                  f"moving≥{_fmt(row.get('min_distance_moving_m'), '.4f')} m"
                  + (" (numba compiles)" if row["first"] else "")
                  + ("" if row["success"] else f"  [{row.get('reason')}]"), flush=True)
    times = [r["planning_time_s"] for r in rows if r.get("planning_time_s") is not None]
    load = os.getloadavg()
    summary = {"runs": len(rows), "successes": sum(bool(r["success"]) for r in rows),
               "median_planning_s": statistics.median(times) if times else None,
               "max_planning_s": max(times) if times else None,
               "loadavg": load, "cpus": os.cpu_count(), "python": sys.version.split()[0]}
    print(f"\n{summary['successes']}/{summary['runs']} succeed; planning median "
          f"{_fmt(summary['median_planning_s'], '.2f')} s, max "
          f"{_fmt(summary['max_planning_s'], '.2f')} s; load {load[0]:.2f} {load[1]:.2f} "
          f"{load[2]:.2f} on {os.cpu_count()} cores")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"summary": summary, "rows": rows}, indent=1, default=str))
    print(f"wrote {a.out}")
    return 0 if summary["successes"] == summary["runs"] else 1


if __name__ == "__main__":
    sys.exit(main())
