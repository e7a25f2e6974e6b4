"""ffplan against Crocoddyl's FDDP / BoxFDDP, side by side, on the planar free-floating tasks.

The Crocoddyl peer (``benchmarks/_crocoddyl_peer.py`` describes the problem: planar root,
``ActuationModelFloatingBase``, zero gravity, RK4, terminal costs on the end effector, base
attitude and velocities, link-point obstacle barriers) is solved (a) from rest with the
hand-tuned weights and (b) from random initial guesses (one per seed: a joint path through a
random via point), so that its robustness is measured, not only its best case. Its torques are
re-simulated on ffplan's model (``pin.aba`` + RK4), the joint trajectory replayed by
``ffplan.simulation.replay.replay_joint_path`` and checked by ffplan's ``CollisionScene`` at
zero margin; the final errors are those of that replay. Crocoddyl's time is the solve's CPU
time (one thread).

ffplan runs in its own (main) venv, by subprocess, as a user runs it:
``ffplan plan SCEN --planner P --seed S [--n-vertices N] -o TMP --quiet`` then
``ffplan verify TMP``. A success is exit 0 of both; the errors are verify's replay of
trajectory.csv; the time is summary.json's ``total_time_s`` (planning and trajectory,
without interpreter start-up; the wall time of the ``plan`` process is recorded too).
A planner that is not available (``plan`` exits 2 or 3) is recorded as n/a.

Table columns: ``med t`` is Crocoddyl's solve CPU time and ffplan's ``total_time_s``;
``med CPU`` is Crocoddyl's solve CPU time and the CPU time of the whole ``ffplan plan``
process (all its threads, interpreter start-up and imports included); errors are the final
end-effector (m) and base attitude (°) errors of the replays, median and worst over the runs;
``free`` counts collision-free runs; ``conv`` counts runs Crocoddyl reported converged;
``n/a`` counts runs whose planner was not available or stopped with an internal error (exit 2
or 3: no run directory), which count as failures.

Cases: ``models/scenarios/paper_planar.toml``, ``paper_planar_double_obstacle.toml`` (0.2 m
box) and the planar tasks of ``models/scenarios/suite/`` when they exist. The peer applies to
planar roots only: 3D suite tasks are listed with n/a (``benchmarks/suite.py`` measures
ffplan on them).

Set-up (once). crocoddyl 3.2 needs pin 4.0 (with pin 4.1 its free forward dynamics return
garbage base accelerations and ``ResidualModelFrameTranslation`` segfaults; pip does not
notice), so it lives in its own venv beside the main one::

    python3 -m venv .venv-croc && . .venv-croc/bin/activate
    pip install "pin>=4.0,<4.1" "crocoddyl>=3.2,<3.3"         # or: the extra [crocoddyl]
    pip install -c <(echo "pin<4.1") example-robot-data yourdfpy numba scipy tqdm tomli-w \\
        u-msgpack-python
    pip install -e . --no-deps

Run (from the repository, with the Crocoddyl venv's python; ffplan's side uses
``.venv/bin/ffplan``, see ``--ffplan``)::

    .venv-croc/bin/python benchmarks/vs_crocoddyl.py --seeds 1 2 3 4 5 --n-vertices 10000

Prints the table and writes ``benchmarks/results/vs_crocoddyl.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _crocoddyl_peer import CrocSetup, CrocWeights, not_applicable, setup_dict, solve  # noqa: E402

from ffplan.scenario import load_scenario  # noqa: E402
from ffplan.scenario.problem import load_problem  # noqa: E402

DEFAULT_CASES = [ROOT / "models/scenarios/paper_planar.toml",
                 ROOT / "models/scenarios/paper_planar_double_obstacle.toml"]


def crocoddyl_status() -> str | None:
    """Why the Crocoddyl peer cannot run in this interpreter (None: it can)."""
    from importlib import metadata

    try:
        import crocoddyl  # noqa: F401
    except ImportError:
        return "crocoddyl not importable here (see the docstring: its own venv)"
    pin_version = tuple(int(x) for x in metadata.version("pin").split(".")[:2])
    if pin_version >= (4, 1):
        return (f"pin {metadata.version('pin')}: crocoddyl 3.2 misbehaves with pin >= 4.1 "
                "(run with the Crocoddyl venv's python)")
    return None


def ffplan_env(ffplan_bin: Path) -> dict[str, str]:
    """The environment of the ffplan subprocesses: this venv's activation removed."""
    env = dict(os.environ)
    here = os.environ.get("VIRTUAL_ENV")
    env.pop("VIRTUAL_ENV", None)
    env.pop("PYTHONPATH", None)
    parts = [p for p in env.get("PATH", "").split(os.pathsep)
             if not (here and p.startswith(here))]
    env["PATH"] = os.pathsep.join([str(ffplan_bin.parent), *parts])
    return env


def parse_verify(text: str) -> dict[str, Any]:
    """``key: value`` lines of ``ffplan verify`` as numbers and booleans."""
    out: dict[str, Any] = {}
    for line in text.splitlines():
        key, sep, value = line.partition(": ")
        if not sep:
            continue
        value = value.strip()
        if value in ("True", "False"):
            out[key] = value == "True"
        else:
            try:
                out[key] = float(value)
            except ValueError:
                out[key] = value
    return out


def children_cpu_s() -> float:
    """CPU time (user + system, s) of the finished child processes so far."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def ffplan_run(ffplan_bin: Path, scenario: Path, planner: str, seed: int, n_vertices: int,
               timeout_s: float, runs_dir: Path | None) -> dict[str, Any]:
    """One ``ffplan plan`` + ``ffplan verify`` by subprocess; its result row."""
    row: dict[str, Any] = {"solver": f"ffplan {planner}", "init": "-", "seed": seed,
                           "success": False, "available": True}
    env = ffplan_env(ffplan_bin)
    with tempfile.TemporaryDirectory(prefix="vs_croc_") as tmp:
        out = (runs_dir / f"{scenario.stem}-{planner}-{seed}" if runs_dir
               else Path(tmp) / "run")
        cmd = [str(ffplan_bin), "plan", str(scenario), "--planner", planner, "--seed", str(seed),
               "-o", str(out), "--quiet", "--overwrite"]
        if planner in ("birrt", "rrt"):
            cmd += ["--n-vertices", str(n_vertices)]
        w0, c0 = time.perf_counter(), children_cpu_s()
        try:
            p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout_s)
        except subprocess.TimeoutExpired:
            row.update(reason=f"timeout after {timeout_s:.0f} s", wall_time_s=timeout_s,
                       process_cpu_s=children_cpu_s() - c0)
            return row
        row["wall_time_s"] = time.perf_counter() - w0
        row["process_cpu_s"] = children_cpu_s() - c0
        row["exit_code"] = p.returncode
        if p.returncode in (2, 3) or not (out / "summary.json").is_file():
            lines = (p.stderr or p.stdout).strip().splitlines()
            row.update(available=False, reason=lines[-1] if lines else f"exit {p.returncode}")
            return row
        s = json.loads((out / "summary.json").read_text())
        for key in ("planning_time_s", "total_time_s", "final_end_effector_error_m",
                    "final_base_attitude_error_deg", "collision_free", "within_joint_limits",
                    "duration_s", "max_abs_torque_nm", "reason", "versions", "steering"):
            if key in s:
                row[key] = s[key]
        row["plan_success"] = bool(s.get("success"))
        w0 = time.perf_counter()
        v = subprocess.run([str(ffplan_bin), "verify", str(out)], env=env, capture_output=True,
                           text=True, timeout=timeout_s)
        row["verify_time_s"] = time.perf_counter() - w0
        rep = parse_verify(v.stdout)
        row["verify_exit_code"] = v.returncode
        row["verify"] = rep
        # the replay of trajectory.csv, as for the Crocoddyl peer
        row["final_end_effector_error_m"] = rep.get("replay_end_effector_error_m",
                                                    row.get("final_end_effector_error_m"))
        row["final_base_attitude_error_deg"] = rep.get(
            "replay_base_attitude_error_deg", row.get("final_base_attitude_error_deg"))
        row["collision_free"] = rep.get("collision_free", row.get("collision_free"))
        row["success"] = p.returncode == 0 and v.returncode == 0
    return row


def crocoddyl_rows(scenario: Path, solvers: list[str], seeds: list[int], setup: CrocSetup
                   ) -> list[dict[str, Any]]:
    """Crocoddyl from rest, then from a random guess per seed, for every solver."""
    sc = load_scenario(scenario)
    problem = load_problem(sc, n_threads=1)
    if sc.duration_s and setup.dt_s <= 0.0:  # the scenario's duration, over the same nodes
        setup = replace(setup, dt_s=sc.duration_s / setup.nodes)
    elif setup.dt_s <= 0.0:
        setup = replace(setup, dt_s=CrocSetup.dt_s)
    rows = []
    for name in solvers:
        for seed in [None, *seeds]:
            rows.append(solve(problem, name, setup, seed))
            show_run(scenario.stem, rows[-1])
    return rows


def is_planar(scenario: Path) -> bool:
    """Whether the scenario's chaser has a planar root."""
    from ffplan.robot.chaser import load_chaser

    sc = load_scenario(scenario)
    chaser = load_chaser(sc.model, base=sc.base, end_effector=sc.end_effector,  # type: ignore[arg-type]
                         load_visuals=False)
    return chaser.base == "planar"


def fmt(x: Any, spec: str = ".2e") -> str:
    return "–" if x is None else format(x, spec)


def show_run(case: str, r: dict[str, Any]) -> None:
    t = r.get("cpu_time_s", r.get("total_time_s"))
    it = r.get("iterations")
    print(f"  {case:<30} {r['solver']:<18} {r.get('init', '-'):<6} seed {str(r['seed']):>4}: "
          f"success={r['success']} time={fmt(t, '.2f')} s "
          f"ee={fmt(r.get('final_end_effector_error_m'))} m "
          f"att={fmt(r.get('final_base_attitude_error_deg'))}° "
          f"free={r.get('collision_free')}"
          + (f" converged={r['converged']} iters={it}" if it is not None else "")
          + (f" ({r['reason']})" if not r.get("available", True) else ""), flush=True)


def summarize(case: str, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """One table line for a (case, solver, init) group."""
    r0 = rows[0]
    out: dict[str, Any] = {"case": case, "solver": r0["solver"], "init": r0.get("init", "-"),
                           "seeds": len(rows)}
    if r0.get("not_applicable") or not any(r.get("available", True) for r in rows):
        out["n_a"] = r0.get("reason", "n/a")
        return out
    ok = [r for r in rows if r.get("available", True)]
    times = [r.get("cpu_time_s", r.get("total_time_s")) for r in ok]
    times = [t for t in times if t is not None]
    ee = [r["final_end_effector_error_m"] for r in ok
          if r.get("final_end_effector_error_m") is not None]
    att = [r["final_base_attitude_error_deg"] for r in ok
           if r.get("final_base_attitude_error_deg") is not None]
    out.update({
        "successes": sum(bool(r["success"]) for r in rows),
        "unavailable": len(rows) - len(ok),
        "median_time_s": float(np.median(times)) if times else None,
        "median_cpu_s": float(np.median([r.get("cpu_time_s", r.get("process_cpu_s"))
                                         for r in ok])),
        "median_wall_s": float(np.median([r["wall_time_s"] for r in ok])),
        "ee_error_median_m": float(np.median(ee)) if ee else None,
        "ee_error_worst_m": float(np.max(ee)) if ee else None,
        "att_error_median_deg": float(np.median(att)) if att else None,
        "att_error_worst_deg": float(np.max(att)) if att else None,
        "collision_free": sum(bool(r.get("collision_free")) for r in ok),
    })
    if "converged" in r0:
        out["converged"] = sum(bool(r["converged"]) for r in rows)
        out["median_iterations"] = float(np.median([r["iterations"] for r in rows]))
    return out


HEADER = (f"{'case':<30} {'solver':<18} {'init':<6} {'seeds':>5} {'success':>7} "
          f"{'n/a':>3} {'med t (s)':>9} {'med CPU':>8} {'ee med (m)':>10} {'ee worst':>9} "
          f"{'att med (°)':>11} {'att worst':>9} {'free':>5} {'conv':>5} {'iters':>6}")


def table_line(s: dict[str, Any]) -> str:
    head = f"{s['case']:<30} {s['solver']:<18} {s['init']:<6} {s['seeds']:>5}"
    if "n_a" in s:
        return f"{head} n/a: {s['n_a']}"
    return (f"{head} {s['successes']:>3}/{s['seeds']:<3} {s.get('unavailable', 0):>3} "
            f"{fmt(s['median_time_s'], '.2f'):>9} "
            f"{fmt(s['median_cpu_s'], '.2f'):>8} "
            f"{fmt(s['ee_error_median_m']):>10} {fmt(s['ee_error_worst_m']):>9} "
            f"{fmt(s['att_error_median_deg']):>11} {fmt(s['att_error_worst_deg']):>9} "
            f"{s['collision_free']:>5} {s.get('converged', '–'):>5} "
            f"{fmt(s.get('median_iterations'), '.0f'):>6}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=Path, nargs="+", default=None,
                    help="scenario files (default: the paper, the doubled obstacle and the "
                         "suite's tasks)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3],
                    help="ffplan's seeds and Crocoddyl's random initial guesses")
    ap.add_argument("--n-vertices", type=int, default=10000, help="birrt vertices per tree")
    ap.add_argument("--planners", nargs="+", default=["birrt", "optimize"])
    ap.add_argument("--solvers", nargs="+", default=["FDDP", "BoxFDDP"],
                    choices=["FDDP", "BoxFDDP"])
    ap.add_argument("--ffplan", type=Path, default=ROOT / ".venv/bin/ffplan",
                    help="the ffplan console script of the main venv")
    ap.add_argument("--no-ffplan", action="store_true", help="Crocoddyl only")
    ap.add_argument("--no-crocoddyl", action="store_true", help="ffplan only")
    ap.add_argument("--nodes", type=int, default=CrocSetup.nodes)
    ap.add_argument("--dt", type=float, default=0.0,
                    help="node interval (s); default: the scenario's [trajectory] duration / "
                         f"nodes, else {CrocSetup.dt_s} s")
    ap.add_argument("--max-iter", type=int, default=CrocSetup.max_iter)
    ap.add_argument("--th-stop", type=float, default=CrocSetup.th_stop)
    ap.add_argument("--weights", type=float, nargs=4, default=None,
                    metavar=("CONTROL", "VELOCITY", "OBSTACLE", "TERMINAL"))
    ap.add_argument("--timeout", type=float, default=900.0, help="per ffplan command (s)")
    ap.add_argument("--runs-dir", type=Path, default=None,
                    help="keep ffplan's run directories here (default: temporary)")
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/vs_crocoddyl.json")
    ap.add_argument("--reprint", type=Path, default=None, metavar="JSON",
                    help="print the table of an earlier run's JSON and exit")
    args = ap.parse_args()
    if args.reprint:
        saved = json.loads(args.reprint.read_text())
        runs = saved["runs"]
        print(saved.get("command", ""))
        print(HEADER)
        for key in dict.fromkeys((r["case"], r["solver"], r.get("init", "-")) for r in runs):
            group = [r for r in runs if (r["case"], r["solver"], r.get("init", "-")) == key]
            print(table_line(summarize(key[0], group)))
        return

    setup = CrocSetup(nodes=args.nodes, dt_s=args.dt, max_iter=args.max_iter,
                      th_stop=args.th_stop)
    if args.weights:
        c, v, o, t = args.weights
        setup = replace(setup, weights=CrocWeights(control=c, velocity=v, obstacle=o,
                                                   joint_limits=o, terminal=t))
    cases = args.cases or [*DEFAULT_CASES,
                           *sorted((ROOT / "models/scenarios/suite").glob("*.toml"))]
    croc_reason = "disabled (--no-crocoddyl)" if args.no_crocoddyl else crocoddyl_status()
    if croc_reason:
        print(f"Crocoddyl: n/a: {croc_reason}")
    if not args.no_ffplan and not args.ffplan.is_file():
        raise SystemExit(f"{args.ffplan}: no ffplan console script (give --ffplan)")
    runs: list[dict[str, Any]] = []
    table: list[dict[str, Any]] = []
    for scenario in cases:
        case = scenario.stem
        groups: list[list[dict[str, Any]]] = []
        try:
            planar = is_planar(scenario)
            skip = None if planar else ("3D root: the Crocoddyl peer here is planar only; "
                                        "ffplan on it: benchmarks/suite.py")
        except Exception as err:  # noqa: BLE001 - a case that does not load here is reported
            planar, skip = False, f"does not load here: {err}"
        if skip is None and croc_reason is None:
            skip = not_applicable(load_problem(load_scenario(scenario), n_threads=1))
        if skip or croc_reason:
            groups.append([{"solver": "crocoddyl", "init": "-", "seed": None,
                            "not_applicable": True, "success": False,
                            "reason": skip or croc_reason}])
        else:
            rows = crocoddyl_rows(scenario, args.solvers, args.seeds, setup)
            for name in args.solvers:
                for init in ("rest", "random"):
                    groups.append([r for r in rows if r["solver"] == f"crocoddyl {name}"
                                   and r["init"] == init])
        if planar and not args.no_ffplan:
            for planner in args.planners:
                rows = []
                for seed in args.seeds:
                    rows.append(ffplan_run(args.ffplan, scenario, planner, seed,
                                           args.n_vertices, args.timeout, args.runs_dir))
                    show_run(case, rows[-1])
                    if not rows[-1]["available"] and rows[-1].get("exit_code") == 2:
                        break  # bad input (e.g. the planner does not exist): same for all seeds
                groups.append(rows)
        for g in groups:
            for r in g:
                r["case"] = case
            runs.extend(g)
            table.append(summarize(case, g))
    print()
    print(HEADER)
    for s in table:
        print(table_line(s))
    import importlib.metadata as md

    from ffplan.versions import versions

    env = versions()
    for dist in ("crocoddyl",):
        try:
            env[dist] = md.version(dist)
        except md.PackageNotFoundError:
            env[dist] = "not installed"
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "ffplan_bin": None if args.no_ffplan else str(args.ffplan),
        "cases": [str(c) for c in cases], "seeds": args.seeds, "n_vertices": args.n_vertices,
        "crocoddyl_setup": {**setup_dict(setup), "dt_s": args.dt or "per case (rows' dt_s)"},
        "versions_this_venv": env,
        "table": table, "runs": runs}, indent=2, default=str))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
