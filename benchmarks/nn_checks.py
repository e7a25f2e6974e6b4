"""Exact metric evaluations per nearest-neighbour query on a grown tree of the paper scenario:
the product-box bound of ffplan.planning.nearest against a Euclidean-ball search (every vertex
whose Euclidean embedding lies within the true nearest distance must be checked).

    python benchmarks/nn_checks.py [--n-vertices 50000] [--queries 320]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from _planbench import ROOT
from scipy.spatial import cKDTree

from ffplan.pipeline import load_problem
from ffplan.planning.birrt import BiRRTOptions, build_birrt
from ffplan.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-vertices", type=int, default=50_000)
    ap.add_argument("--queries", type=int, default=320)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/nn_checks.json")
    args = ap.parse_args()
    sc = load_scenario(ROOT / "models/scenarios/paper_planar.toml").with_overrides(
        n_vertices=args.n_vertices, seed=args.seed)
    problem = load_problem(sc)
    system = problem.system
    result = build_birrt(system, problem.x_start, problem.x_goal,
                         BiRRTOptions(n_vertices=args.n_vertices, k_bi=sc.planner.k_bi,
                                      batch_size=sc.planner.batch_size, seed=args.seed))
    tree_a, tree_b = result.trees
    nn = tree_a.nn
    rng = np.random.default_rng(0)
    kinds = {"random goal": system.sample(rng, args.queries),
             "vertex of tree B": tree_b.states[rng.integers(0, tree_b.size, args.queries)]}
    counted = {"n": 0}
    scan = nn._scan

    def counting_scan(queries, owner, points, best_d, best_i):  # type: ignore[no-untyped-def]
        counted["n"] += len(points)
        scan(queries, owner, points, best_d, best_i)

    nn._scan = counting_scan  # type: ignore[method-assign]
    ball = cKDTree(nn.emb[: nn.size])
    rows = []
    print("exact metric checks per query")
    print(f"{'query':<18} {'product-box bound':>18} {'Euclidean ball':>15}")
    for kind, queries in kinds.items():
        counted["n"] = 0
        _, d = nn.nearest(queries)
        box = counted["n"] / len(queries)
        inside = ball.query_ball_point(system.embed(queries), d, return_length=True)
        rows.append({"query": kind, "product_box": box, "euclidean_ball": float(np.mean(inside)),
                     "n_vertices": nn.size})
        print(f"{kind:<18} {box:>18.0f} {np.mean(inside):>15.0f}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"rows": rows}, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
