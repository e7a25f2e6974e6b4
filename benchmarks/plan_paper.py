"""Tree growth on the paper scenario: wall time, vertices/s and the dynamics / NN / collision
split at several tree sizes; prints whether the target (50,000 vertices per tree in ≤ 5 s, one
process, issue 22) is met and writes it into the JSON.

    python benchmarks/plan_paper.py [--sizes 10000 50000 200000] [--seed 1] [--batch-size 32]
                                    [--repeat 1]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

from _planbench import HEADER, ROOT, grow_median, line, write

#: the target: this many vertices per tree grown in at most this wall time (s)
TARGET_VERTICES, TARGET_WALL_S = 50_000, 5.0


def target(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The target's verdict from the row of TARGET_VERTICES (None: that size was not run)."""
    row = next((r for r in rows if r["n_vertices"] == TARGET_VERTICES), None)
    met = None if row is None else bool(row["wall_s"] <= TARGET_WALL_S)
    return {"n_vertices": TARGET_VERTICES, "wall_s_max": TARGET_WALL_S, "met": met,
            "wall_s": None if row is None else row["wall_s"],
            "load_average": list(os.getloadavg())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10_000, 50_000, 200_000])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--batch-size", type=int, default=None,
                    help="iterations per batched round (default: the scenario's)")
    ap.add_argument("--repeat", type=int, default=1,
                    help="runs per size; the row is the run of median wall time")
    ap.add_argument("--scenario", type=Path, default=ROOT / "models/scenarios/paper_planar.toml")
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/plan_paper.json")
    args = ap.parse_args()
    print(HEADER)
    rows = []
    for n in args.sizes:
        extra = {} if args.batch_size is None else {"batch_size": args.batch_size}
        rows.append(grow_median(args.scenario, n, args.seed, args.repeat, **extra))
        print(line(rows[-1]), flush=True)
    verdict = target(rows)
    if verdict["met"] is None:
        print(f"target ({TARGET_VERTICES:,} per tree in <= {TARGET_WALL_S} s): not measured "
              f"(add {TARGET_VERTICES} to --sizes)")
    else:
        print(f"target ({TARGET_VERTICES:,} per tree in <= {TARGET_WALL_S} s): "
              f"{'met' if verdict['met'] else 'NOT met'}, {verdict['wall_s']:.2f} s "
              f"(load average {verdict['load_average'][0]:.2f})")
    for row in rows:
        row["target"] = verdict
    write(args.json, rows)


if __name__ == "__main__":
    main()
