"""Plan the paper scenario for several seeds; print a table and write JSON.

    python benchmarks/paper_seeds.py --seeds 10 --n-vertices 50000
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from ffplan.pipeline import plan
from ffplan.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--n-vertices", type=int, default=50_000)
    ap.add_argument("--scenario", type=Path, default=ROOT / "models/scenarios/paper_planar.toml")
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/paper_seeds.json")
    args = ap.parse_args()
    base = load_scenario(args.scenario)
    rows = []
    print(f"{'seed':>4} {'d_AB':>9} {'n_AB':>6} {'ee err (m)':>11} {'att err (deg)':>13} "
          f"{'free':>5} {'plan (s)':>8} {'total (s)':>9}")
    for seed in range(1, args.seeds + 1):
        t0 = time.perf_counter()
        out = plan(base.with_overrides(seed=seed, n_vertices=args.n_vertices))
        s = out.summary
        rows.append({k: s[k] for k in ("seed", "d_ab", "n_ab", "final_end_effector_error_m",
                                       "final_base_attitude_error_deg", "collision_free",
                                       "success", "planning_time_s", "total_time_s")})
        print(f"{seed:>4} {s['d_ab']:>9.5f} {s['n_ab']:>6} {s['final_end_effector_error_m']:>11.5f}"
              f" {s['final_base_attitude_error_deg']:>13.4f} {str(s['collision_free']):>5}"
              f" {s['planning_time_s']:>8.1f} {time.perf_counter() - t0:>9.1f}", flush=True)
    ee = np.array([r["final_end_effector_error_m"] for r in rows])
    att = np.array([r["final_base_attitude_error_deg"] for r in rows])
    print(f"mean ee {ee.mean():.5f} m (max {ee.max():.5f}); mean attitude {att.mean():.4f} deg"
          f" (max {att.max():.4f}); collision-free {sum(r['collision_free'] for r in rows)}"
          f"/{len(rows)}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"n_vertices": args.n_vertices, "runs": rows}, indent=2))


if __name__ == "__main__":
    main()
