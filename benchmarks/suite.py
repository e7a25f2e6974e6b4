"""The steering suite: every task × seeds × planners, to a verified plan.

    python benchmarks/suite.py                       # models/scenarios/suite/*.toml, 5 seeds
    python benchmarks/suite.py --seeds 2 --planners optimize
    python benchmarks/suite.py models/scenarios/paper_planar.toml --seeds 5
    python benchmarks/suite.py --planners optimize --clearance 0.02      # a 2 cm keep-out
    python benchmarks/suite.py --planners optimize --desired-clearance 0.05
    python benchmarks/suite.py --merge a.json b.json    # the table of a suite split in two

``--clearance C`` sets ``[planner] clearance`` (the hard distance from every obstacle) to C,
a mission-like keep-out around the target's panels and bodies; an obstacle that the start or
the goal pose is already closer to than C (the grasp fixture) keeps its own ``clearance``: half
of that distance, rounded down to the millimetre. ``--desired-clearance D`` sets the soft
``[planner] desired_clearance``. The table reports the smallest obstacle distance of the
continuous verdict (``summary.json`` ``clearance``) and the joint motion (sum over the rows of
the joint steps' 2-norm, rad).

Each run is planned in this process (``ffplan.run.plan.plan``), written as a run directory and
checked by ``ffplan verify``'s replay of trajectory.csv (no forward simulation: that is the
replay test of the contract). "Time" is plan + write + verify wall time; "plan" is the
summary's ``total_time_s`` (``ffplan.run.plan.plan`` alone). A run counts as a
success when the plan says so *and* the replay is within the scenario's tolerances,
collision-free and within the joint limits. Prints a table and writes
benchmarks/results/suite.json.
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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def keep_out(sc: Any, clearance: float) -> Any:
    """The scenario with a hard clearance C from every obstacle but the grasp fixture."""
    import dataclasses

    from ffplan.scenario.problem import load_problem

    problem = load_problem(sc, n_threads=1)
    scene, chaser, kind = problem.scene, problem.chaser, problem.chaser.kind
    near = np.full(len(sc.obstacles), np.inf)
    for theta, att in ((problem.start_joints, problem.start_att),
                       (problem.goal_joints, problem.goal_att)):
        q = kind.layout.configuration(chaser.model, theta, kind.element(att), problem.r_cm)
        for k, (_, _, d, _, _) in enumerate(scene.pair_distances(q)):
            j = scene.pair_obstacle[k]
            if j >= 0:
                near[j] = min(near[j], d)
    obstacles = [ob if near[j] >= clearance else dataclasses.replace(
        ob, clearance_m=float(np.floor(500.0 * near[j]) / 1000.0))
        for j, ob in enumerate(sc.obstacles)]
    return dataclasses.replace(sc, obstacles=obstacles)


def joint_motion(theta: Any) -> float:
    """Sum over the rows of the joint steps' 2-norm (rad)."""
    return float(np.sum(np.linalg.norm(np.diff(np.asarray(theta), axis=0), axis=1)))


def run_one(scenario: Path, planner: str, seed: int, n_vertices: int | None,
            clearance: float | None = None, desired: float | None = None) -> dict[str, Any]:
    from ffplan.errors import FfplanError
    from ffplan.run.plan import plan
    from ffplan.run.rundir import write_run
    from ffplan.run.verify import verify_run
    from ffplan.scenario import load_scenario

    t0, c0 = time.perf_counter(), time.process_time()
    row: dict[str, Any] = {"task": scenario.stem, "planner": planner, "seed": seed}
    try:
        sc = load_scenario(scenario).with_overrides(algorithm=planner, seed=seed,
                                                    n_vertices=n_vertices, clearance=clearance,
                                                    desired_clearance=desired)
        if clearance is not None:
            sc = keep_out(sc, clearance)
        out = plan(sc)
        with tempfile.TemporaryDirectory() as tmp:
            run = write_run(out, Path(tmp) / "run")
            v = verify_run(run, forward=False)
    except FfplanError as err:
        row.update(success=False, reason=f"{type(err).__name__}: {err}",
                   time_s=time.perf_counter() - t0, cpu_s=time.process_time() - c0)
        return row
    s = out.summary
    steering, clear, quality = s.steering, s.clearance, s.path_quality
    row.update(
        success=bool(s.success and v.ok),
        reason=s.reason,
        time_s=time.perf_counter() - t0,
        cpu_s=time.process_time() - c0,  # one thread per plan: the wall time of an idle core
        planning_time_s=s.planning_time_s,
        plan_total_s=s.total_time_s,
        gap_deg=s.straight_path_gap_deg,
        ee_error_m=v.report["replay_end_effector_error_m"],
        attitude_error_deg=v.report["replay_base_attitude_error_deg"],
        collision_free=v.report["collision_free"],
        within_limits=v.report["within_joint_limits"],
        min_clearance_m=steering.min_clearance_m if steering else None,
        largest_joint_deviation_rad=steering.largest_joint_deviation_rad if steering else None,
        seed_path=steering.seed if steering else None,
        min_obstacle_distance_m=clear.min_obstacle_distance_m if clear else None,
        min_self_distance_m=clear.self_pairs.min_distance_m
        if clear and clear.self_pairs else None,
        fixtures={o.name: o.clearance_m for o in (clear.obstacles if clear else ())
                  if clearance is not None and o.clearance_m < clearance},
        joint_motion_rad=joint_motion(out.trajectory.theta),
        length_ratio=quality.length_ratio if quality else None,
        largest_joint_excursion_rad=quality.largest_joint_excursion_rad if quality else None,
    )
    return row


def _fmt(x: float | None, spec: str) -> str:
    return "–" if x is None else format(x, spec)


def table(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["task"], r["planner"]), []).append(r)
    out = []
    for (task, planner), rs in groups.items():
        ok = [r for r in rs if r["success"]]
        times = [r["time_s"] for r in ok]
        gaps = [r["gap_deg"] for r in rs if "gap_deg" in r]
        out.append({
            "task": task, "planner": planner,
            "gap_deg": gaps[0] if gaps else None,
            "runs": len(rs), "successes": len(ok),
            "median_time_s": statistics.median(times) if times else None,
            "worst_time_s": max(times) if times else None,
            "median_cpu_s": _median([r.get("cpu_s") for r in ok]),
            "median_plan_s": statistics.median([r["plan_total_s"] for r in ok
                                                if "plan_total_s" in r]) if ok else None,
            "worst_ee_error_m": max((r["ee_error_m"] for r in ok), default=None),
            "worst_attitude_error_deg": max((r["attitude_error_deg"] for r in ok), default=None),
            "min_clearance_m": min((r["min_clearance_m"] for r in ok
                                    if r.get("min_clearance_m") is not None), default=None),
            "largest_joint_deviation_rad": max((r["largest_joint_deviation_rad"] for r in ok
                                                if r.get("largest_joint_deviation_rad")
                                                is not None), default=None),
            "median_min_obstacle_distance_m": _median([r.get("min_obstacle_distance_m")
                                                       for r in ok]),
            "min_self_distance_m": min((r["min_self_distance_m"] for r in ok
                                        if r.get("min_self_distance_m") is not None),
                                       default=None),
            "median_joint_motion_rad": _median([r.get("joint_motion_rad") for r in ok]),
        })
    return out


def _median(values: list[Any]) -> float | None:
    vals = [v for v in values if v is not None]
    return statistics.median(vals) if vals else None


def print_table(summary: list[dict[str, Any]]) -> None:
    print("| task | gap (°) | planner | successes | median time (s) | worst time (s) | "
          "median CPU (s) | median plan (s) | worst ee error (m) | worst attitude error (°) | "
          "min clearance (m) | "
          "largest joint deviation (rad) | median min obstacle distance (m) | "
          "min self distance (m) | median joint motion (rad) |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for g in summary:
        print(f"| {g['task']} | {_fmt(g['gap_deg'], '.2f')} | {g['planner']} | "
              f"{g['successes']}/{g['runs']} | {_fmt(g['median_time_s'], '.2f')} | "
              f"{_fmt(g['worst_time_s'], '.2f')} | {_fmt(g.get('median_cpu_s'), '.2f')} | "
              f"{_fmt(g.get('median_plan_s'), '.2f')} | "
              f"{_fmt(g['worst_ee_error_m'], '.1e')} | "
              f"{_fmt(g['worst_attitude_error_deg'], '.1e')} | "
              f"{_fmt(g['min_clearance_m'], '.4f')} | "
              f"{_fmt(g['largest_joint_deviation_rad'], '.2f')} | "
              f"{_fmt(g['median_min_obstacle_distance_m'], '.4f')} | "
              f"{_fmt(g['min_self_distance_m'], '.4f')} | "
              f"{_fmt(g['median_joint_motion_rad'], '.2f')} |")
    runs = sum(g["runs"] for g in summary if g["planner"] == "optimize")
    ok = sum(g["successes"] for g in summary if g["planner"] == "optimize")
    if runs:
        print(f"\noptimize: {ok}/{runs} task × seed runs succeed ({100 * ok / runs:.0f} %)")
        times = [g["median_time_s"] for g in summary if g["planner"] == "optimize"
                 and g["median_time_s"] is not None]
        if times:
            print(f"median of the task medians {statistics.median(times):.2f} s, worst "
                  f"{max(g['worst_time_s'] or 0.0 for g in summary):.2f} s")
        cpu = [g["median_cpu_s"] for g in summary if g["planner"] == "optimize"
               and g.get("median_cpu_s") is not None]
        if cpu:  # what the times are on an idle core (the machine may be shared)
            print(f"median of the task medians in CPU time {statistics.median(cpu):.2f} s, "
                  f"load average {os.getloadavg()[0]:.1f} at the end")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", type=Path,
                    help="scenario files (default: models/scenarios/suite/*.toml)")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--planners", nargs="+", default=["optimize", "birrt"])
    ap.add_argument("--n-vertices", type=int, default=None,
                    help="birrt vertices per tree (default: the scenario's)")
    ap.add_argument("--clearance", type=float, default=None,
                    help="[planner] clearance for every obstacle but the grasp fixture (m)")
    ap.add_argument("--desired-clearance", type=float, default=None,
                    help="[planner] desired_clearance (m)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "suite.json")
    ap.add_argument("--merge", nargs="+", type=Path, default=None, metavar="JSON",
                    help="instead: the table of the runs of several earlier --out files (one "
                         "suite split over processes)")
    args = ap.parse_args(argv)
    if args.merge:
        rows = [r for f in args.merge for r in json.loads(f.read_text())["rows"]]
        print_table(table(rows))
        return 0
    files = args.scenarios or sorted((ROOT / "models" / "scenarios" / "suite").glob("*.toml"))
    if not files:
        print("no scenarios", file=sys.stderr)
        return 2
    rows = []
    for f in files:
        for planner in args.planners:
            for seed in range(1, args.seeds + 1):
                r = run_one(f, planner, seed, args.n_vertices if planner != "optimize" else None,
                            args.clearance, args.desired_clearance)
                rows.append(r)
                print(f"  {r['task']:<28} {planner:<9} seed {seed}: "
                      f"{'ok ' if r['success'] else 'FAIL'} {r['time_s']:6.2f} s "
                      f"{'' if r['success'] else r['reason'][:110]}", flush=True)
    summary = table(rows)
    print()
    print_table(summary)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"rows": rows, "summary": summary}, indent=2, default=str))
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
