"""Planar turns the suite does not hold: random variants of ``planar_turn_40``, to a verified plan.

    python benchmarks/random_planar.py                          # 20 variants, 40° turns
    python benchmarks/random_planar.py --count 10 --turn 90 --out benchmarks/results/r90.json

Each variant moves the paper's obstacle (centre 0.7–1.1 m from the origin, ±23° of the x
axis) and the goal end effector (0.6–1.3 m, ±34°), and turns the satellite by ±``--turn``
degrees; everything else is ``models/scenarios/suite/planar_turn_40.toml``. Variants the CLI
would refuse (goal out of reach or in collision at the goal attitude, start in collision) are
drawn again. Each is planned with ``optimize`` and checked as ``benchmarks/suite.py`` does
(plan + write + ``verify``'s replay). Prints one row per variant and the success rate, and
writes JSON (the variants' scenario files go next to it, so a failure can be re-run).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
BASE = ROOT / "models" / "scenarios" / "suite" / "planar_turn_40.toml"


def variant(rng: np.random.Generator, turn_deg: float) -> dict[str, Any]:
    """One random variant of the base scenario (a TOML table)."""
    data = tomllib.loads(BASE.read_text())
    r, a = rng.uniform(0.6, 1.3), rng.uniform(-0.6, 0.6)
    data["goal"]["end_effector"] = [float(r * np.cos(a)), float(r * np.sin(a))]
    data["goal"]["base_attitude"] = [float(np.deg2rad(rng.choice([-1.0, 1.0]) * turn_deg))]
    ro, ao = rng.uniform(0.7, 1.1), rng.uniform(-0.4, 0.4)
    data["obstacles"][0]["center"] = [float(ro * np.cos(ao)), float(ro * np.sin(ao))]
    return data


def accepted(path: Path) -> bool:
    """Whether ``ffplan plan`` would take the scenario (its checks before planning)."""
    from ffplan.errors import FfplanError
    from ffplan.scenario import load_scenario
    from ffplan.scenario.preflight import preflight
    from ffplan.scenario.problem import load_problem

    try:
        sc = load_scenario(path)
        preflight(sc)
        load_problem(sc)
    except FfplanError:
        return False
    return True


def main(argv: list[str] | None = None) -> int:
    from suite import run_one

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--turn", type=float, default=40.0, help="satellite turn (deg)")
    ap.add_argument("--seed", type=int, default=0, help="draws the variants")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/random_planar.json")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    folder = args.out.with_suffix("")
    folder.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    drawn = 0
    while len(rows) < args.count:
        path = folder / f"variant_{len(rows):03d}.toml"
        path.write_text(tomli_w.dumps(variant(rng, args.turn)))
        drawn += 1
        if not accepted(path):
            continue
        row = run_one(path, "optimize", 1, None)
        rows.append(row)
        ok = "ok  " if row["success"] else "FAIL"
        gap = row.get("gap_deg", float("nan"))
        seed = row.get("seed_path") or ""
        print(f"  {path.stem}  gap {gap:6.2f}°  {ok} {row['time_s']:6.2f} s  {seed}"
              f"{'' if row['success'] else '  ' + str(row['reason'])[:100]}", flush=True)
    wins = [r for r in rows if r["success"]]
    times = [r["time_s"] for r in wins]
    print(f"\noptimize: {len(wins)}/{len(rows)} random {args.turn:g}° planar turns succeed "
          f"({drawn - len(rows)} variants redrawn); median {statistics.median(times):.2f} s, "
          f"worst {max(times):.2f} s" if times else "\noptimize: no success")
    args.out.write_text(json.dumps({"turn_deg": args.turn, "seed": args.seed,
                                    "successes": len(wins), "runs": rows}, indent=1,
                                   default=float))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
