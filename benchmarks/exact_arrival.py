"""Exact arrival on the paper scenario: final errors before and after the correction.

Plans N seeds, writes each run directory, replays its trajectory.csv (ffplan verify without the
torque simulation) and prints d_AB, the uncorrected errors (the paper's joint shift), the
replayed errors of the corrected plan, collisions and the correction's wall time.

    python benchmarks/exact_arrival.py [--seeds 20] [--n-vertices 5000] [--base-mass-scale 1.5]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ffplan.run.plan import plan
from ffplan.run.rundir import write_run
from ffplan.run.verify import verify_run
from ffplan.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parents[1]
HEADER = (f"{'seed':>4} {'d_AB':>8} {'unc ee (m)':>10} {'unc att (°)':>11} {'ee (m)':>9} "
          f"{'att (°)':>9} {'free':>5} {'conv':>5} {'iters':>5} {'corr (s)':>8} {'plan (s)':>8}")


def with_mass_scale(sc: Scenario, scale: float) -> Scenario:
    """Scale base mass and inertia (the written scenario.toml has it too)."""
    return dataclasses.replace(sc, base_mass_scale=scale)


def run_seed(base: Scenario, seed: int, n_vertices: int, workdir: Path) -> dict[str, Any]:
    """Plan one seed, write its run directory and replay trajectory.csv."""
    out = plan(base.with_overrides(seed=seed, n_vertices=n_vertices))
    s = out.summary
    outdir = workdir / f"seed{seed}"
    write_run(out, outdir)
    rep = verify_run(outdir, forward=False).report
    ea = s.exact_arrival
    return {
        "seed": seed, "d_ab": s.d_ab, "n_ab": s.n_ab,
        "uncorrected_end_effector_error_m": s.uncorrected_end_effector_error_m,
        "uncorrected_base_attitude_error_deg": s.uncorrected_base_attitude_error_deg,
        "replay_end_effector_error_m": rep["replay_end_effector_error_m"],
        "replay_base_attitude_error_deg": rep["replay_base_attitude_error_deg"],
        "collision_free": rep["collision_free"], "within_joint_limits": rep["within_joint_limits"],
        "converged": ea is not None and ea.converged,
        "iterations": ea.iterations if ea else 0, "rounds": ea.rounds if ea else 0,
        "correction_time_s": ea.time_s if ea else 0.0,
        "max_correction_rad": ea.max_correction_rad if ea else 0.0,
        "planning_time_s": s.planning_time_s, "total_time_s": s.total_time_s,
        "success": s.success, "reason": s.reason,
    }


def line(r: dict[str, Any]) -> str:
    return (f"{r['seed']:>4} {r['d_ab']:>8.4f} {r['uncorrected_end_effector_error_m']:>10.4f} "
            f"{r['uncorrected_base_attitude_error_deg']:>11.4f} "
            f"{r['replay_end_effector_error_m']:>9.1e} {r['replay_base_attitude_error_deg']:>9.1e} "
            f"{str(r['collision_free']):>5} {str(r['converged']):>5} {r['iterations']:>5} "
            f"{r['correction_time_s']:>8.2f} {r['planning_time_s']:>8.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="seeds 1..N")
    ap.add_argument("--n-vertices", type=int, default=5000)
    ap.add_argument("--base-mass-scale", type=float, default=1.0,
                    help="scale base mass and inertia (Table V: 0.5, 1.5)")
    ap.add_argument("--scenario", type=Path, default=ROOT / "models/scenarios/paper_planar.toml")
    ap.add_argument("--json", type=Path, default=None,
                    help="default benchmarks/results/exact_arrival[_mass<scale>].json")
    args = ap.parse_args()
    base = with_mass_scale(load_scenario(args.scenario), args.base_mass_scale)
    tag = "" if args.base_mass_scale == 1.0 else f"_mass{args.base_mass_scale:g}"
    path = args.json or ROOT / f"benchmarks/results/exact_arrival{tag}.json"
    print(f"{base.name}: n_vertices={args.n_vertices}, base mass/inertia ×{args.base_mass_scale:g}")
    print(HEADER)
    rows = []
    with tempfile.TemporaryDirectory(prefix="ffplan-exact-arrival-") as tmp:
        for seed in range(1, args.seeds + 1):
            rows.append(run_seed(base, seed, args.n_vertices, Path(tmp)))
            print(line(rows[-1]), flush=True)
    ee = np.array([r["replay_end_effector_error_m"] for r in rows])
    att = np.array([r["replay_base_attitude_error_deg"] for r in rows])
    corr = np.array([r["correction_time_s"] for r in rows])
    plan_s = np.array([r["planning_time_s"] for r in rows])
    print(f"max replayed errors: {ee.max():.2e} m, {att.max():.2e}°; "
          f"collision-free {sum(r['collision_free'] for r in rows)}/{len(rows)}; "
          f"converged {sum(r['converged'] for r in rows)}/{len(rows)}; "
          f"correction {corr.mean():.2f} s mean ({corr.max():.2f} max) vs planning "
          f"{plan_s.mean():.1f} s mean")
    from ffplan.versions import versions

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"scenario": base.name, "n_vertices": args.n_vertices,
                                "base_mass_scale": args.base_mass_scale, "runs": rows,
                                "versions": versions()}, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
