"""Tree growth beside other work: the paper scenario alone, beside busy processes, pinned.

    python benchmarks/contention.py [--n-vertices 10000] [--repeat 3] [--threads 1 2]

Each case grows the paper scenario's trees (bi-RRT, seed 1) in a fresh process, with the
default thread count (one) and, for comparison, any other ``--threads``:

* alone;
* beside one busy process (a Python loop spinning), then beside two;
* pinned to one core (``taskset -c 0``), alone.

The cases of a repeat run back to back, so that they share the machine's background load;
each time is the median over the repeats, and every measurement records the load average
before it. Prints the ratios against the targets of issue 22 — beside one busy process at most
1.3x the time alone, and alone never slower than pinned to one core (5 % allowed for noise) —
checks that every case grew the same trees, and writes benchmarks/results/contention.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from _planbench import ROOT, grow

PAPER = ROOT / "models/scenarios/paper_planar.toml"
#: targets: beside one busy process / alone, and alone / pinned (the 5 % is run-to-run noise)
BESIDE_ONE_MAX, PINNED_MAX = 1.3, 1.05
SPIN = "while True: pass"


def _load() -> float:
    return os.getloadavg()[0]


def _child(n_vertices: int, n_threads: int) -> None:
    row = grow(PAPER, n_vertices, seed=1, n_threads=n_threads)
    print(json.dumps({k: row[k] for k in ("wall_s", "threads", "n_ab", "d_ab",
                                          "trees_sha256")}))


def _measure(n_vertices: int, n_threads: int, busy: int, pinned: bool) -> dict[str, Any]:
    """One growth in a fresh process beside ``busy`` spinning processes."""
    spinners = [subprocess.Popen([sys.executable, "-c", SPIN]) for _ in range(busy)]
    try:
        time.sleep(0.5 if busy else 0.0)  # let the spinners reach their loop
        load = _load()
        prefix = ["taskset", "-c", "0"] if pinned else []
        done = subprocess.run([*prefix, sys.executable, __file__, "--child", str(n_vertices),
                               str(n_threads)], capture_output=True, text=True, check=True)
    finally:
        for p in spinners:
            p.kill()
            p.wait()
    row = json.loads(done.stdout.strip().splitlines()[-1])
    row["load_before"] = load
    return row


def _cases(threads: list[int]) -> list[tuple[str, int, int, bool]]:
    """(name, threads, busy processes, pinned)."""
    out = []
    for k in threads:
        tag = f"{k} thread{'s' if k > 1 else ''}"
        out += [(f"{tag}, alone", k, 0, False), (f"{tag}, beside 1 busy", k, 1, False),
                (f"{tag}, beside 2 busy", k, 2, False)]
    out.append(("1 thread, pinned to core 0, alone", 1, 0, True))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-vertices", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2],
                    help="thread counts to measure (1 is ffplan's default)")
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/contention.json")
    ap.add_argument("--child", type=int, nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        _child(*args.child)
        return 0
    cases = _cases(sorted(set(args.threads) | {1}))
    runs: dict[str, list[dict[str, Any]]] = {name: [] for name, *_ in cases}
    cores = len(os.sched_getaffinity(0))
    print(f"paper scenario, {args.n_vertices} vertices per tree, seed 1, {cores} cores; "
          f"load average at the start {os.getloadavg()}", flush=True)
    for rep in range(args.repeat):
        for name, k, busy, pinned in cases:
            row = _measure(args.n_vertices, k, busy, pinned)
            runs[name].append(row)
            print(f"  repeat {rep + 1}: {name:<36} {row['wall_s']:7.2f} s  "
                  f"(load {row['load_before']:.2f})", flush=True)
    median = {name: statistics.median(r["wall_s"] for r in rows) for name, rows in runs.items()}
    alone, pinned = median["1 thread, alone"], median["1 thread, pinned to core 0, alone"]
    print(f"\n{'case':<36} {'median (s)':>10} {'/ alone':>8} {'/ pinned':>9}")
    for name, t in median.items():
        print(f"{name:<36} {t:10.2f} {t / alone:8.2f} {t / pinned:9.2f}")
    beside_one = median["1 thread, beside 1 busy"] / alone
    targets = {
        "beside_one_over_alone": beside_one, "beside_one_max": BESIDE_ONE_MAX,
        "beside_one_met": beside_one <= BESIDE_ONE_MAX,
        "alone_over_pinned": alone / pinned, "alone_over_pinned_max": PINNED_MAX,
        "pinned_met": alone / pinned <= PINNED_MAX,
    }
    hashes = {r["trees_sha256"] for rows in runs.values() for r in rows}
    print(f"\nbeside one busy process / alone: {beside_one:.2f} (target <= {BESIDE_ONE_MAX}: "
          f"{'met' if targets['beside_one_met'] else 'NOT met'})")
    print(f"alone / pinned to one core: {alone / pinned:.2f} (target <= {PINNED_MAX}: "
          f"{'met' if targets['pinned_met'] else 'NOT met'})")
    print(f"trees: {'the same in every case' if len(hashes) == 1 else 'DIFFERENT'} "
          f"({', '.join(sorted(h[:12] for h in hashes))})")
    from ffplan.versions import versions

    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({
        "n_vertices": args.n_vertices, "cores": cores, "targets": targets,
        "same_trees": len(hashes) == 1, "versions": versions(),
        "rows": [{"case": name, "median_wall_s": median[name], "runs": rows}
                 for name, rows in runs.items()]}, indent=2))
    print(f"wrote {args.json}")
    return 0 if targets["beside_one_met"] and targets["pinned_met"] and len(hashes) == 1 else 1


if __name__ == "__main__":
    sys.exit(main())
