"""Exact metric evaluations per nearest-neighbour query on a grown tree of the paper scenario:
the product-box bound of ffplan.planning.nearest against a Euclidean-ball search (every vertex
whose Euclidean embedding lies within the true nearest distance must be checked), and the
time per query of the compiled search the planner uses.

    python benchmarks/nn_checks.py [--n-vertices 50000] [--queries 2000]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from _planbench import ROOT
from scipy.spatial import cKDTree

from ffplan.planning import BiRRTPlanner, TreeRecord
from ffplan.planning.nearest import NearestNeighbors
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import load_problem


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-vertices", type=int, default=50_000)
    ap.add_argument("--queries", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/nn_checks.json")
    args = ap.parse_args()
    sc = load_scenario(ROOT / "models/scenarios/paper_planar.toml").with_overrides(
        n_vertices=args.n_vertices, seed=args.seed)
    problem = load_problem(sc)
    system = problem.system
    trees = BiRRTPlanner(sc.planner.tree).solve(problem).record(TreeRecord)
    assert trees is not None
    tree_a, tree_b = trees.trees
    compiled = tree_a.nn
    # the NumPy path (metric callable) over the same points, to count its exact evaluations
    nn = NearestNeighbors(system.dim, system.distance, system.embed, system.embedding.groups)
    for chunk in np.array_split(tree_a.states, max(1, tree_a.size // 32)):
        nn.add(chunk)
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
    print(f"{'query':<18} {'product-box bound':>18} {'Euclidean ball':>15} "
          f"{'compiled µs/query':>18}")
    for kind, queries in kinds.items():
        counted["n"] = 0
        _, d = nn.nearest(queries)
        box = counted["n"] / len(queries)
        inside = ball.query_ball_point(system.embed(queries), d, return_length=True)
        compiled.nearest(queries[:1])  # compiled (or loaded from numba's cache) before timing
        t0 = time.perf_counter()
        _, d_compiled = compiled.nearest(queries)
        us = (time.perf_counter() - t0) / len(queries) * 1e6
        assert np.allclose(d_compiled, d, rtol=1e-12, atol=1e-14)
        rows.append({"query": kind, "product_box": box, "euclidean_ball": float(np.mean(inside)),
                     "compiled_us_per_query": us, "threads": compiled.n_threads,
                     "n_vertices": nn.size})
        print(f"{kind:<18} {box:>18.0f} {np.mean(inside):>15.0f} {us:>18.1f}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"rows": rows}, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
