"""Uniform against time-optimal timing of the same plans: duration, limits, both verified.

    python benchmarks/timing.py                       # the suite and the paper scenario
    python benchmarks/timing.py models/scenarios/suite/planar_turn_40.toml

Each task is planned once with ``--planner optimize`` (its own settings otherwise) and the
same path is timed twice (``ffplan.run.plan.finish``): as the scenario says (``uniform``:
the suite's 60 s, the paper's 0.1 rad/s peak rate) and ``time-optimal`` (``[trajectory]
duration`` dropped; torque limits ``[limits] torque``, else the URDF's effort; rate limits
the URDF's). Both runs are written and checked by ``ffplan verify`` with the torque
simulation. A run counts as verified when verify says so, its replay ends within 1e-9° of
what the summary reports, and the PD-tracked simulation ends within the scenario's
tolerances; the time-optimal run's torques must be within their limits to 1 %. The table also
gives the shortest uniform duration within the same limits ("at limits": the uniform run's
duration times max(√torque ratio, rate ratio), as torques scale as 1/c² and rates as 1/c) and
the time-optimal duration's ratio to it. Prints a table (and the load) and writes
benchmarks/results/timing.json (after every task); ``--table`` prints the table of a JSON.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def timed_run(problem: Any, planned: Any, out: Path) -> dict[str, Any]:
    """Finish, write and verify one timing of a planned path; its row of the table."""
    from ffplan.run.plan import finish
    from ffplan.run.rundir import write_run
    from ffplan.run.verify import verify_run

    t0 = time.perf_counter()
    outcome = finish(problem, planned, t0)
    timing_s = time.perf_counter() - t0
    s = outcome.summary
    write_run(outcome, out)
    t1 = time.perf_counter()
    v = verify_run(out).report
    sc = problem.scenario
    replay_ok = abs(v["replay_base_attitude_error_deg"] - s.final_base_attitude_error_deg) <= 1e-9
    forward_ok = (v["forward_end_effector_error_m"] <= sc.tol_end_effector_m
                  and v["forward_base_attitude_error_deg"] <= sc.tol_attitude_deg)
    timing = s.get("timing", {})
    assert isinstance(timing, dict)
    return {"success": s.success, "reason": s.reason, "duration_s": s.duration_s,
            "rows": int(outcome.trajectory.t.size), "finish_s": timing_s,
            "verify_s": time.perf_counter() - t1,
            "max_torque_ratio": timing.get("max_torque_ratio"),
            "max_joint_velocity_ratio": timing.get("max_joint_velocity_ratio"),
            "torque_limits_from": timing.get("torque_limits_from"),
            "toppra": timing.get("toppra"),
            "final_base_attitude": s.final_base_attitude,
            "verify": {k: v[k] for k in v if k.startswith(("replay_", "forward_", "within"))},
            "verified": bool(v["within_tolerance"] and replay_ok and forward_ok)}


def run_task(scenario: Path, tmp: Path) -> dict[str, Any]:
    """Plan a task once; time, write and verify it uniformly and time-optimally."""
    from ffplan.run.planners import run_planner
    from ffplan.scenario import load_scenario
    from ffplan.scenario.problem import load_problem

    sc = load_scenario(scenario).with_overrides(algorithm="optimize")
    problem = load_problem(sc, n_threads=1)
    t0 = time.perf_counter()
    planned = run_planner(problem, None)
    plan_s = time.perf_counter() - t0
    uniform = timed_run(problem, planned, tmp / f"{scenario.stem}_uniform")
    optimal_sc = dataclasses.replace(sc, timing="time-optimal", duration_s=None)
    optimal = timed_run(dataclasses.replace(problem, scenario=optimal_sc), planned,
                        tmp / f"{scenario.stem}_optimal")
    ratio = optimal["duration_s"] / uniform["duration_s"]
    same_arrival = max(abs(a - b) for a, b in zip(uniform["final_base_attitude"],
                                                  optimal["final_base_attitude"], strict=True))
    torque_ok = (optimal["max_torque_ratio"] or 0.0) <= 1.01
    return {"task": scenario.stem, "plan_s": plan_s, "uniform": uniform, "time_optimal": optimal,
            "duration_ratio": ratio, "final_attitude_difference_rad": same_arrival,
            "ok": bool(uniform["verified"] and optimal["verified"] and torque_ok
                       and ratio < 1.0)}


def uniform_at_limits_s(uniform: dict[str, Any]) -> float:
    """The shortest uniform duration within the same limits: torques scale as 1/c², rates 1/c."""
    return float(uniform["duration_s"] * max(np.sqrt(uniform["max_torque_ratio"]),
                                             uniform["max_joint_velocity_ratio"]))


def print_table(rows: list[dict[str, Any]], load: list[float]) -> None:
    print(f"\n{'task':<24} {'uniform s':>9} {'optimal s':>9} {'ratio':>7} {'at limits s':>11} "
          f"{'ratio':>6} {'torque':>7} "
          f"{'rate':>6} {'Δatt rad':>8} {'replay°':>8} {'fwd ee m':>9} {'fwd att°':>9} "
          f"{'finish s':>11} {'verified':>8}")
    for r in rows:
        u, o = r["uniform"], r["time_optimal"]
        verified = "yes" if u["verified"] and o["verified"] else "NO"
        tight = uniform_at_limits_s(u)
        print(f"{r['task']:<24} {u['duration_s']:9.3f} {o['duration_s']:9.3f} "
              f"{r['duration_ratio']:7.4f} {tight:11.3f} {o['duration_s'] / tight:6.3f} "
              f"{o['max_torque_ratio']:7.4f} "
              f"{o['max_joint_velocity_ratio']:6.3f} {r['final_attitude_difference_rad']:8.1e} "
              f"{max(x['verify']['replay_base_attitude_error_deg'] for x in (u, o)):8.1e} "
              f"{o['verify']['forward_end_effector_error_m']:9.2e} "
              f"{o['verify']['forward_base_attitude_error_deg']:9.2e} "
              f"{u['finish_s']:5.2f}/{o['finish_s']:5.2f} "
              f"{verified:>8}")
    ok = sum(r["ok"] for r in rows)
    ratios = sorted(r["duration_ratio"] for r in rows)
    tight = sorted(r["time_optimal"]["duration_s"] / uniform_at_limits_s(r["uniform"])
                   for r in rows)
    print(f"\n{ok} of {len(rows)} tasks: both timings verified, the time-optimal torques within "
          f"1 % of their limits and shorter; duration ratio {ratios[0]:.4f} to {ratios[-1]:.4f} "
          f"(median {statistics.median(ratios):.4f}); against the shortest uniform timing "
          f"within the same limits {tight[0]:.3f} to {tight[-1]:.3f} (median "
          f"{statistics.median(tight):.3f}); load at the end {load[0]:.2f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", type=Path,
                    help="scenario files (default: the suite and the paper scenario)")
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/timing.json")
    ap.add_argument("--table", action="store_true", help="print the table of --json and stop")
    args = ap.parse_args(argv)
    if args.table:
        data = json.loads(args.json.read_text())
        print_table(data["rows"], data["load"])
        return 0
    tasks = args.scenarios or [*sorted((ROOT / "models/scenarios/suite").glob("*.toml")),
                               ROOT / "models/scenarios/paper_planar.toml"]
    print(f"load {os.getloadavg()}", flush=True)
    rows = []
    args.json.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for f in tasks:
            rows.append(run_task(f, Path(tmp)))
            r = rows[-1]
            print(f"{r['task']:<24} uniform {r['uniform']['duration_s']:.3f} s, time-optimal "
                  f"{r['time_optimal']['duration_s']:.3f} s ({r['duration_ratio']:.4f}), "
                  f"{'ok' if r['ok'] else 'NOT ok'}", flush=True)
            load = list(os.getloadavg())  # written after every task: a long run keeps its rows
            args.json.write_text(json.dumps({"load": load, "rows": rows}, indent=2))
    print_table(rows, load)
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
