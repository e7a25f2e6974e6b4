"""Is a plan the same on one core and on all? sha256 of trajectory.csv, pinned and not.

    python benchmarks/core_count.py                  # the suite (seed 1) and the paper task
    python benchmarks/core_count.py models/scenarios/suite/ur5_handle_transfer.toml

Each scenario is planned twice with ``ffplan plan``: pinned to core 0 (``taskset -c 0``: one
core for BLAS, Pinocchio's thread pools and numba) and with every core this process may use.
The paper scenario is planned with ``--planner optimize``. Prints one line per task and writes
benchmarks/results/core_count.json.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

from _planbench import plan_sha256

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", type=Path)
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/core_count.json")
    args = ap.parse_args()
    tasks = args.scenarios or [*sorted((ROOT / "models/scenarios/suite").glob("*.toml")),
                               ROOT / "models/scenarios/paper_planar.toml"]
    cores = len(os.sched_getaffinity(0))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for f in tasks:
            one = plan_sha256(f, Path(tmp) / f"one_{f.stem}", prefix=("taskset", "-c", "0"))
            many = plan_sha256(f, Path(tmp) / f"many_{f.stem}")
            rows.append({"task": f.stem, "one_core": one, "all_cores": many,
                         "same": one is not None and one == many})
            print(f"{f.stem:<28} {'same' if rows[-1]['same'] else 'DIFFERENT'}  "
                  f"{(one or '-')[:12]} {(many or '-')[:12]}", flush=True)
    same = sum(r["same"] for r in rows)
    print(f"\n{same} of {len(rows)} trajectory.csv files are the same on 1 and {cores} cores")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"cores": cores, "rows": rows}, indent=2))
    return 0 if same == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
