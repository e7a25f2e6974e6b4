"""Do two commits plan the same? sha256 of trajectory.csv for every suite task, planned by both.

    python benchmarks/same_plans.py e630c4b            # the suite (seed 1) and the paper task
    python benchmarks/same_plans.py e630c4b --json benchmarks/results/same_plans.json

The other commit is checked out into a temporary git worktree and run with its own sources on
``PYTHONPATH`` (the installed dependencies are shared); this checkout plans with the installed
ffplan. The paper scenario is planned with ``--planner optimize`` (its birrt trees take
minutes). Prints one line per task and writes JSON.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from _planbench import plan_sha256

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("commit", help="the commit to compare with (any git revision)")
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/same_plans.json")
    args = ap.parse_args()
    tasks = sorted((ROOT / "models/scenarios/suite").glob("*.toml"))
    tasks.append(ROOT / "models/scenarios/paper_planar.toml")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        other = Path(tmp) / "other"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(other),
                        args.commit], check=True, capture_output=True)
        try:
            for f in tasks:
                old = plan_sha256(f, Path(tmp) / f"old_{f.stem}", src=other / "src")
                new = plan_sha256(f, Path(tmp) / f"new_{f.stem}")
                rows.append({"task": f.stem, "other": old, "this": new, "same": old == new})
                print(f"{f.stem:<28} {'same' if old == new else 'DIFFERENT'}  "
                      f"{(old or '-')[:12]} {(new or '-')[:12]}", flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(other)],
                           capture_output=True)
    same = sum(r["same"] for r in rows)
    print(f"\n{same} of {len(rows)} trajectory.csv files are the same")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"commit": args.commit, "rows": rows}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
