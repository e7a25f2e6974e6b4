"""Tree growth on the 3D scenarios: vertices/s per tree for the six- and seven-DoF chasers,
split by dynamics / NN / collision, with all 2^n controls and with a random subset
(target: ≥ 1,000 vertices/s per tree for six-DoF).

    python benchmarks/plan_3d.py [--n-vertices 5000] [--subsets 0 16 8] [--repeat 1]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from _planbench import HEADER, ROOT, grow_median, line, write

SCENARIOS = ("ur5_capture.toml", "panda_redundant.toml")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-vertices", type=int, default=5000)
    ap.add_argument("--subsets", type=int, nargs="+", default=[0, 16, 8],
                    help="control_subset values (0: all 2^n sign vectors)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=1,
                    help="runs per row; the row is the run of median wall time")
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/plan_3d.json")
    args = ap.parse_args()
    print(HEADER + f" {'controls':>8}")
    rows = []
    for name in SCENARIOS:
        for subset in args.subsets:
            row = grow_median(ROOT / "models/scenarios" / name, args.n_vertices, args.seed,
                              args.repeat, control_subset=subset)
            rows.append(row)
            print(line(row) + f" {row['n_controls']:>8}", flush=True)
    write(args.json, rows)


if __name__ == "__main__":
    main()
