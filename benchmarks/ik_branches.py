"""The goal's IK branch against a 200-random-seed DLS search, over the suite and bundled tasks.

For each scenario with an end-effector goal: the joint travel ‖θ_goal − θ_start‖ of the branch
ffplan chooses (``Problem.goal_branches``), the least travel of the solutions that keep the
planning clearance among 200 uniform random DLS seeds (the search that covered a 6R arm's
branches unevenly), whether the choice is at least as near (to 1e-6 rad), the branches found,
the DLS seeds run and the time of the branch search against the 200 seeds.

    python benchmarks/ik_branches.py [--seeds 200] [FILE ...]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from _planbench import ROOT

from ffplan.robot.ik import IKGoal, _solve_from, goal_branches
from ffplan.robot.ik_branches import nearest_turn
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import (
    Problem,
    goal_checker,
    goal_clearance,
    goal_end_effector_target,
    load_problem,
)


def random_search(problem: Problem, n_seeds: int) -> float:
    """Least travel of the solutions keeping the clearance from ``n_seeds`` uniform seeds."""
    chaser, kind = problem.chaser, problem.chaser.kind
    target, rot = goal_end_effector_target(problem.scenario, chaser)
    R = kind.matrix(kind.element(problem.goal_att))
    keeps = goal_checker(problem.scene, chaser, problem.goal_att, problem.r_cm, with_margin=True)
    lo, hi = chaser.lower_limits, chaser.upper_limits
    best = np.inf
    for seed in np.random.default_rng(2026).uniform(lo, hi, size=(n_seeds, chaser.n_joints)):
        theta, res = _solve_from(chaser, seed, target, rot, R, problem.r_cm, 200, 1e-10)
        theta = nearest_turn(theta, problem.start_joints, lo, hi)
        if res < 1e-10 and np.all(theta > lo) and np.all(theta < hi) and keeps(theta):
            best = min(best, float(np.linalg.norm(theta - problem.start_joints)))
    return best


def branch_search_time(problem: Problem) -> float:
    """Time (s) of the branch search ``load_problem`` runs, once more."""
    chaser, kind = problem.chaser, problem.chaser.kind
    target, rot = goal_end_effector_target(problem.scenario, chaser)
    args = (problem.scene, chaser, problem.goal_att, problem.r_cm)
    t0 = time.perf_counter()
    goal = IKGoal(target, kind.matrix(kind.element(problem.goal_att)), problem.r_cm, rot)
    goal_branches(chaser, goal, problem.start_joints, is_free=goal_checker(*args),
                  keeps_clearance=goal_checker(*args, with_margin=True),
                  clearance=goal_clearance(*args))
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path)
    ap.add_argument("--seeds", type=int, default=200)
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/ik_branches.json")
    args = ap.parse_args()
    files = args.files or [ROOT / "models/scenarios/ur5_capture.toml",
                           ROOT / "models/scenarios/panda_redundant.toml",
                           *sorted((ROOT / "models/scenarios/suite").glob("*.toml"))]
    print(f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'task':<24} {'DoF':>3} {'goal':<8} {'chosen (rad)':>12} "
          f"{f'{args.seeds} seeds (rad)':>15} {'nearest':>8} {'branches':>8} {'DLS':>4} "
          f"{'search (s)':>10} {f'{args.seeds} seeds (s)':>13}")
    rows = []
    for path in files:
        problem = load_problem(load_scenario(path), n_threads=1)
        found = problem.goal_branches
        if found is None:
            continue
        chosen = found.branches[0].travel_rad
        t_search = branch_search_time(problem)
        t0 = time.perf_counter()
        best = random_search(problem, args.seeds)
        t_random = time.perf_counter() - t0
        goal = "pose" if problem.scenario.goal_end_effector_attitude is not None else "position"
        row = {"task": path.stem, "dof": problem.chaser.n_joints, "goal": goal,
               "chosen_travel_rad": chosen, "random_best_travel_rad": best,
               "nearest": bool(chosen <= best + 1e-6), "branches": len(found.branches),
               "usable_branches": len(found.usable()), "dls_runs": found.dls_runs,
               "search_s": t_search, "random_s": t_random}
        rows.append(row)
        print(f"{path.stem:<24} {row['dof']:>3} {goal:<8} {chosen:>12.4f} {best:>15.4f} "
              f"{'yes' if row['nearest'] else 'NO':>8} {len(found.branches):>8} "
              f"{found.dls_runs:>4} {t_search:>10.2f} {t_random:>13.2f}", flush=True)
    print(f"nearest on {sum(r['nearest'] for r in rows)}/{len(rows)}; load average "
          f"{os.getloadavg()[0]:.2f}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"rows": rows, "seeds": args.seeds}, indent=1) + "\n",
                         encoding="utf-8")


if __name__ == "__main__":
    main()
