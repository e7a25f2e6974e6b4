"""Plan the paper scenario for several seeds; print a table and write JSON.

The final errors are those of a replay of the written trajectory (eq. 26-27): "paper" is the
plan as the paper builds it (connection by joint shift, smoothing), "exact" the same plan after
the exact-arrival correction (the default; ``[planner] exact_arrival = false`` skips it).

    python benchmarks/paper_seeds.py --seeds 10 --n-vertices 50000 [--base-mass-scale 1.5]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ffplan.run.plan import plan
from ffplan.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("seed", "d_ab", "n_ab", "uncorrected_end_effector_error_m",
        "uncorrected_base_attitude_error_deg", "final_end_effector_error_m",
        "final_base_attitude_error_deg", "collision_free", "success", "planning_time_s",
        "total_time_s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--n-vertices", type=int, default=50_000)
    ap.add_argument("--base-mass-scale", type=float, default=1.0)
    ap.add_argument("--scenario", type=Path, default=ROOT / "models/scenarios/paper_planar.toml")
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/paper_seeds.json")
    args = ap.parse_args()
    base = load_scenario(args.scenario)
    if args.base_mass_scale != 1.0:
        from dataclasses import replace

        base = replace(base, base_mass_scale=args.base_mass_scale)
    rows = []
    print(f"{'seed':>4} {'d_AB':>9} {'n_AB':>6} {'paper ee (m)':>12} {'paper att (°)':>13} "
          f"{'exact ee (m)':>12} {'exact att (°)':>13} {'free':>5} {'plan (s)':>8} "
          f"{'total (s)':>9}")
    for seed in range(1, args.seeds + 1):
        out = plan(base.with_overrides(seed=seed, n_vertices=args.n_vertices))
        s = out.summary
        rows.append({k: s.get(k) for k in KEYS})
        print(f"{seed:>4} {s.d_ab:>9.2e} {s.n_ab:>6} "
              f"{s.uncorrected_end_effector_error_m:>12.2e} "
              f"{s.uncorrected_base_attitude_error_deg:>13.2e} "
              f"{s.final_end_effector_error_m:>12.2e} "
              f"{s.final_base_attitude_error_deg:>13.2e}"
              f" {str(s.collision_free):>5} {s.planning_time_s:>8.1f}"
              f" {s.total_time_s:>9.1f}", flush=True)

    def stats(key: str) -> str:
        v = np.array([r[key] for r in rows], dtype=float)
        return f"mean {v.mean():.3g}, max {v.max():.3g}"

    print(f"paper: ee {stats('uncorrected_end_effector_error_m')} m; attitude "
          f"{stats('uncorrected_base_attitude_error_deg')} deg")
    print(f"exact: ee {stats('final_end_effector_error_m')} m; attitude "
          f"{stats('final_base_attitude_error_deg')} deg; collision-free "
          f"{sum(bool(r['collision_free']) for r in rows)}/{len(rows)}; success "
          f"{sum(bool(r['success']) for r in rows)}/{len(rows)}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"n_vertices": args.n_vertices,
                                     "base_mass_scale": args.base_mass_scale, "runs": rows},
                                    indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
