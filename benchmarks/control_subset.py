"""The effect of trying a random subset of the 2^n bang-bang controls per extension on the
bundled 3D scenarios: for each subset size and seed, plan (as `ffplan plan` does), write the run
directory, verify it (`ffplan verify`, with the forward simulation) and print d_AB, the
uncorrected errors, the planning time and whether it verified.

    python benchmarks/control_subset.py [--seeds 5] [--subsets 8 16] [--scenarios ur5_capture]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from _planbench import ROOT

from ffplan.run.plan import plan
from ffplan.run.rundir import write_run
from ffplan.run.verify import verify_run
from ffplan.scenario import load_scenario

HEADER = (f"{'scenario':<16} {'controls':>8} {'seed':>4} {'d_AB':>7} {'unc ee (mm)':>11} "
          f"{'unc att (°)':>11} {'plan (s)':>8} {'verified':>8}")


def run(name: str, subset: int, seed: int, workdir: Path) -> dict[str, Any]:
    sc = load_scenario(ROOT / "models/scenarios" / f"{name}.toml").with_overrides(
        control_subset=subset, seed=seed)
    out = plan(sc)
    outdir = workdir / f"{name}_{subset}_{seed}"
    write_run(out, outdir)
    s = out.summary
    return {"scenario": name, "control_subset": subset, "seed": seed, "d_ab": s.d_ab,
            "uncorrected_end_effector_error_m": s.uncorrected_end_effector_error_m,
            "uncorrected_base_attitude_error_deg": s.uncorrected_base_attitude_error_deg,
            "planning_time_s": s.planning_time_s, "success": s.success,
            "verified": verify_run(outdir).ok}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds 1..N")
    ap.add_argument("--subsets", type=int, nargs="+", default=[8, 16])
    ap.add_argument("--scenarios", nargs="+", default=["ur5_capture", "panda_redundant"])
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/control_subset.json")
    args = ap.parse_args()
    print(HEADER)
    rows = []
    with tempfile.TemporaryDirectory(prefix="ffplan-subset-") as tmp:
        for name in args.scenarios:
            for subset in args.subsets:
                for seed in range(1, args.seeds + 1):
                    r = run(name, subset, seed, Path(tmp))
                    rows.append(r)
                    print(f"{name:<16} {subset:>8} {seed:>4} {r['d_ab']:>7.4f} "
                          f"{r['uncorrected_end_effector_error_m'] * 1e3:>11.1f} "
                          f"{r['uncorrected_base_attitude_error_deg']:>11.3f} "
                          f"{r['planning_time_s']:>8.1f} {str(r['verified']):>8}", flush=True)
                group = [r for r in rows if r["scenario"] == name and r["control_subset"] == subset]
                d = np.array([r["d_ab"] for r in group])
                t = np.array([r["planning_time_s"] for r in group])
                print(f"{name} with {subset} controls: verified "
                      f"{sum(r['verified'] for r in group)}/{len(group)}, d_AB {d.min():.3f}–"
                      f"{d.max():.3f}, planning {t.min():.1f}–{t.max():.1f} s")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"rows": rows}, indent=2) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
