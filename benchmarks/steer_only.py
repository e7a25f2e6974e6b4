"""The steering alone: ``ffplan.optimize.planner.plan_path`` on a scenario, per seed.

    python benchmarks/steer_only.py models/scenarios/suite/planar_turn_180.toml --seeds 1 2 3 4 5

Prints one JSON line per seed: success, reason, time, the seed path used, the seeds tried and
the time each took, QP iterations, free control points and output rows. ``--list-seeds K``
instead builds the first K seed paths the planner would steer (their names, with the circles
of a cyclic seed, and the time each took to build) and steers none. No run directory is
written and nothing is verified (``benchmarks/suite.py`` does both); this is how the loop
counts and steering times of the planar 135° and 180° turns in the README and the issue notes
were measured.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from ffplan.optimize.planner import plan_path, seeds
from ffplan.run.planners import optimize_options
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import load_problem


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenario", type=Path)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--list-seeds", type=int, default=0, metavar="K",
                    help="only build the first K seed paths, and print them")
    args = ap.parse_args()
    base = load_scenario(args.scenario)
    for seed in args.seeds:
        tree = dataclasses.replace(base.planner.tree, seed=seed)
        sc = dataclasses.replace(base, planner=dataclasses.replace(base.planner, tree=tree))
        problem = load_problem(sc, n_threads=1)
        t0 = time.perf_counter()
        if args.list_seeds:
            built = []
            for _, seed_path in zip(range(args.list_seeds), seeds(problem), strict=False):
                built.append({"seed_path": seed_path.name,
                              "built_after_s": round(time.perf_counter() - t0, 1)})
            print(json.dumps({"scenario": args.scenario.name, "seed": seed, "seeds": built}),
                  flush=True)
            continue
        res = plan_path(problem, optimize_options(problem.scenario))
        rep = res.report
        print(json.dumps({
            "scenario": args.scenario.name, "seed": seed, "success": res.success,
            "reason": res.reason, "time_s": round(time.perf_counter() - t0, 1),
            "seed_used": rep.get("seed"), "tried": rep.get("seeds_tried"),
            "seed_times_s": [round(x, 1) for x in rep.get("seed_times_s", [])],
            "iterations": rep.get("iterations"), "n_free": rep.get("n_free"),
            "output_samples": rep.get("output_samples")}), flush=True)


if __name__ == "__main__":
    main()
