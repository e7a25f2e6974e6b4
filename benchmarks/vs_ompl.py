"""ffplan's bi-RRT against OMPL's kinodynamic planners on the same free-floating system.

The OMPL peers (control::RRT and control::KPIECE1, OMPL ≥ 1.6 Python bindings, ``pip install
ompl``) plan in the same state space (ffplan's state vector [θ, v, ψ] of the planar paper
chaser) with the same propagator: one OMPL propagation step is one ffplan tree extension
(FreeFloatingSystem.propagate: k_RK RK4 steps of the bang-bang-then-damping law, the sign
vector taken from the signs of OMPL's sampled control), the same validity check (joint limits,
coal collision with the planner's clearance) and a goal region on the end-effector position and
the satellite attitude (the scenario's tolerances). Each OMPL planner gets the planning time
ffplan's bi-RRT needed for the same seed. The bi-RRT's errors are those of its final
trajectory (after connection, smoothing and the exact-arrival correction); an OMPL solution is a
propagated state sequence, so its errors are those of its last state.

    python benchmarks/vs_ompl.py --n-vertices 3000 --seeds 1 2

Planar scenarios only (OMPL's real-vector space holds the yaw, not a quaternion).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ffplan.dynamics.workspace import ChaserWorkspace
from ffplan.run.plan import plan
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import Problem, load_problem

ROOT = Path(__file__).resolve().parents[1]


def ompl_run(problem: Problem, planner_name: str, budget_s: float, seed: int,
             max_steps: int) -> dict[str, Any]:
    """One OMPL planner on the problem; returns its result row."""
    from ompl import base as ob
    from ompl import control as oc
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    system, sc = problem.system, problem.scenario
    if not problem.chaser.kind.layout.planar_root:
        raise SystemExit("vs_ompl.py supports planar scenarios only")
    ws = ChaserWorkspace(system)
    dim, n = system.dim, system.n
    nvb = problem.chaser.nv_base
    o = system.options
    center = float(system.attitude_center[0])
    psi_range = float(o.attitude_range_rad)

    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    lows = np.concatenate([system.lower, [-0.5, -0.5, -1.0], -3.0 * np.ones(n),
                           [center - psi_range]])
    highs = np.concatenate([system.upper, [0.5, 0.5, 1.0], 3.0 * np.ones(n),
                            [center + psi_range]])
    assert lows.size == dim and nvb == 3
    for i in range(dim):
        bounds.setLow(i, float(lows[i]))
        bounds.setHigh(i, float(highs[i]))
    space.setBounds(bounds)
    # KPIECE's grid: the joints and the attitude (cell sizes chosen by OMPL)
    space.registerDefaultProjection(
        ob.RealVectorOrthogonalProjectionEvaluator(space, [*range(n), dim - 1]))
    cspace = oc.RealVectorControlSpace(space, n)
    cbounds = ob.RealVectorBounds(n)
    cbounds.setLow(-o.u_rrt_nm)
    cbounds.setHigh(o.u_rrt_nm)
    cspace.setBounds(cbounds)
    ss = oc.SimpleSetup(cspace)
    counts = {"propagations": 0, "validity_checks": 0}
    extension_s = o.k_rk * o.t_rk_s

    def to_array(state: Any) -> np.ndarray:
        return np.fromiter((state[i] for i in range(dim)), dtype=float, count=dim)

    def propagate(start: Any, control: Any, duration: float, result: Any) -> None:
        x = to_array(start)
        signs = np.where(np.array([control[j] for j in range(n)]) < 0.0, -1.0, 1.0)
        for _ in range(max(1, int(round(duration / extension_s)))):
            cand, _ = system.propagate(x[None, :], np.ones(1), signs[None, None, :])
            x = cand[0, 0]
            counts["propagations"] += 1
        for i in range(dim):
            result[i] = float(x[i])

    def is_valid(state: Any) -> bool:
        counts["validity_checks"] += 1
        x = to_array(state)
        if np.any(x < lows) or np.any(x > highs):
            return False
        return bool(system.is_valid(x[None, :])[0])

    def errors(x: np.ndarray) -> tuple[float, float]:
        ee = ws.end_effector(x)
        ee_err = float(np.linalg.norm(ee - problem.goal_ee[:2]))
        att_err = float(np.rad2deg(system.attitude_distance(x, problem.goal_state)))
        return ee_err, att_err

    class Goal(ob.GoalRegion):
        def __init__(self, si: Any) -> None:
            super().__init__(si)
            self.setThreshold(1.0)

        def distanceGoal(self, state: Any) -> float:  # noqa: N802 - OMPL's name
            ee_err, att_err = errors(to_array(state))
            return max(ee_err / sc.tol_end_effector_m, att_err / sc.tol_attitude_deg)

    ss.setStatePropagator(propagate)
    ss.setStateValidityChecker(is_valid)
    si = ss.getSpaceInformation()
    si.setPropagationStepSize(extension_s)
    si.setMinMaxControlDuration(1, max_steps)
    start = space.allocState()
    for i in range(dim):
        start[i] = float(problem.start_state[i])
    ss.setStartState(start)
    ss.setGoal(Goal(si))
    planner = {"RRT": oc.RRT, "KPIECE1": oc.KPIECE1}[planner_name](si)
    ss.setPlanner(planner)
    t0 = time.perf_counter()
    status = ss.solve(budget_s)
    wall = time.perf_counter() - t0
    exact = bool(ss.haveExactSolutionPath())
    row: dict[str, Any] = {"planner": f"OMPL {planner_name}", "seed": seed,
                           "budget_s": budget_s, "time_s": wall, "status": str(status),
                           "success": exact, **counts,
                           "work": f"{counts['propagations']} extensions"}
    if ss.haveSolutionPath():
        path = ss.getSolutionPath()
        last = to_array(path.getState(path.getStateCount() - 1))
        row["final_end_effector_error_m"], row["final_base_attitude_error_deg"] = errors(last)
        row["path_states"] = int(path.getStateCount())
        row["path_duration_s"] = float(sum(path.getControlDurations()))
    else:
        row["final_end_effector_error_m"] = row["final_base_attitude_error_deg"] = None
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", type=Path, default=ROOT / "models/scenarios/paper_planar.toml")
    ap.add_argument("--n-vertices", type=int, default=3000, help="bi-RRT vertices per tree")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--max-steps", type=int, default=10,
                    help="OMPL: most extensions per motion (control duration)")
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/vs_ompl.json")
    args = ap.parse_args()
    from ompl import util as ou

    # OMPL's generator can be seeded once per process, before its first use: the runs below
    # draw from it in a fixed order, so the whole benchmark is reproducible
    ou.RNG.setSeed(args.seeds[0])
    base = load_scenario(args.scenario)
    rows: list[dict[str, Any]] = []
    header = (f"{'planner':<14} {'seed':>4} {'budget (s)':>10} {'time (s)':>9} {'success':>7} "
              f"{'ee err (m)':>11} {'att err (°)':>11} {'work':>16}")
    print(header)

    def show(r: dict[str, Any]) -> None:
        ee, att = r["final_end_effector_error_m"], r["final_base_attitude_error_deg"]
        print(f"{r['planner']:<14} {r['seed']:>4} {r['budget_s']:>10.1f} {r['time_s']:>9.1f} "
              f"{str(r['success']):>7} {'–' if ee is None else f'{ee:.4g}':>11} "
              f"{'–' if att is None else f'{att:.4g}':>11} {r['work']:>16}",
              flush=True)

    for seed in args.seeds:
        scenario = base.with_overrides(seed=seed, n_vertices=args.n_vertices, algorithm="birrt")
        t0 = time.perf_counter()
        out = plan(scenario, n_threads=1)
        s = out.summary
        budget = max(1.0, float(s.planning_time_s))
        ffrow = {"planner": "ffplan bi-RRT", "seed": seed, "budget_s": budget,
                 "time_s": float(s.planning_time_s), "success": bool(s.success),
                 "final_end_effector_error_m": s.final_end_effector_error_m,
                 "final_base_attitude_error_deg": s.final_base_attitude_error_deg,
                 "uncorrected_end_effector_error_m": s.get("uncorrected_end_effector_error_m"),
                 "uncorrected_base_attitude_error_deg":
                     s.get("uncorrected_base_attitude_error_deg"),
                 "d_ab": s.d_ab, "n_vertices": args.n_vertices,
                 "tree_vertices": int(sum(s.tree_sizes)),
                 "work": f"{int(sum(s.tree_sizes))} vertices",
                 "total_time_s": time.perf_counter() - t0}
        rows.append(ffrow)
        show(ffrow)
        problem = load_problem(scenario, n_threads=1)
        for name in ("RRT", "KPIECE1"):
            row = ompl_run(problem, name, budget, seed, args.max_steps)
            rows.append(row)
            show(row)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"scenario": str(args.scenario),
                                     "n_vertices": args.n_vertices, "runs": rows}, indent=2))
    print(f"wrote {args.json}")
    sys.stdout.flush()
    sys.stderr.flush()
    # the OMPL bindings (nanobind) report their module-level objects as "leaked" at exit
    os._exit(0)


if __name__ == "__main__":
    main()
