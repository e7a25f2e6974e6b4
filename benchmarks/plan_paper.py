"""Tree growth on the paper scenario: wall time, vertices/s and the dynamics / NN / collision
split at several tree sizes (target: 50,000 per tree in ≤ 20 s on 2 cores).

    python benchmarks/plan_paper.py [--sizes 10000 50000 200000] [--seed 1] [--batch-size 32]
                                    [--repeat 1]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from _planbench import HEADER, ROOT, grow_median, line, write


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
    write(args.json, rows)


if __name__ == "__main__":
    main()
