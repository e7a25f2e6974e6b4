"""Capture tasks the suite does not bundle: new spin axes, rates, capture times and drifts.

    python benchmarks/capture_variants.py             # 13 variants, planned and verified
    python benchmarks/capture_variants.py --seed 3    # other random spin axes

Each variant keeps a bundled task's target pose at t_c (so its grasp frame is where the
bundled task's is at t_c) and changes how the target gets there: the spin axis (random,
``--seed``), the rate, t_c and, in one variant per chaser, a drift. A constant spin ω' from
R(0) = exp(−[ω']× t_c)·R(t_c) reaches the same R(t_c); a drift v from p(0) = p(t_c) − v·t_c.
UR5 and Panda variants of ``ur5_spin_3`` / ``panda_spin_3`` (full 6D captures), planar ones of
``planar_spin_2`` (position and linear velocity). Every run is planned and verified by forward
simulation as in ``benchmarks/capture.py``; prints a table and writes
benchmarks/results/capture_variants.json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import tomli_w

sys.path.insert(0, str(Path(__file__).resolve().parent))
from capture import run_one  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CAPTURE = ROOT / "models" / "scenarios" / "capture"
#: (rate deg/s, t_c s, drift m/s or None) of the 3D and the planar variants
VARIANTS_3D = [(2.0, 10.0, None), (5.0, 10.0, None), (3.0, 20.0, None),
               (4.0, 15.0, [0.002, -0.001, 0.0])]
VARIANTS_PLANAR = [(-3.0, 20.0, None), (1.0, 10.0, None), (4.0, 15.0, [0.003, 0.0]),
                   (-5.0, 25.0, None), (8.0, 20.0, None)]


def _zyx(R: np.ndarray) -> list[float]:
    return [float(a) for a in pin.rpy.matrixToRpy(R)[::-1]]


def _rot(a: list[float]) -> np.ndarray:
    return np.asarray(pin.rpy.rpyToMatrix(a[2], a[1], a[0]))


def _drifted(d: dict[str, Any], drift: list[float] | None, t_c: float) -> None:
    if drift is not None:
        d["target"]["velocity"] = drift
        d["target"]["position"] = [p - v * t_c for p, v in zip(d["target"]["position"], drift,
                                                                strict=True)]


def variants(seed: int) -> list[dict[str, Any]]:
    """The variants' scenario tables."""
    rng = np.random.default_rng(seed)
    out = []
    for base in ("ur5_spin_3", "panda_spin_3"):
        data = tomllib.loads((CAPTURE / f"{base}.toml").read_text())
        tg = data["target"]
        R_tc = pin.exp3(np.array(tg["angular_velocity"]) * data["goal"]["capture_time"]) \
            @ _rot(tg["attitude"])
        for k, (rate, t_c, drift) in enumerate(VARIANTS_3D):
            axis = rng.normal(size=3)
            w = math.radians(rate) * axis / np.linalg.norm(axis)
            d = json.loads(json.dumps(data))
            d["name"], d["goal"]["capture_time"] = f"{base}_v{k}", t_c
            d["target"]["angular_velocity"] = [float(x) for x in w]
            d["target"]["attitude"] = _zyx(pin.exp3(-w * t_c) @ R_tc)
            _drifted(d, drift, t_c)
            out.append(d)
    data = tomllib.loads((CAPTURE / "planar_spin_2.toml").read_text())
    yaw_tc = data["target"]["attitude"][0] + data["target"]["angular_velocity"][0] \
        * data["goal"]["capture_time"]
    for k, (rate, t_c, drift) in enumerate(VARIANTS_PLANAR):
        d = json.loads(json.dumps(data))
        w = math.radians(rate)
        d["name"], d["goal"]["capture_time"] = f"planar_v{k}", t_c
        d["target"]["angular_velocity"], d["target"]["attitude"] = [w], [yaw_tc - w * t_c]
        _drifted(d, drift, t_c)
        out.append(d)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, default=7, help="of the random spin axes")
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "capture_variants.json")
    a = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for d in variants(a.seed):
            path = Path(tmp) / f"{d['name']}.toml"
            path.write_text(tomli_w.dumps(d))
            row = run_one(path, 1)
            row.update(rate_deg_s=math.degrees(float(np.linalg.norm(
                d["target"]["angular_velocity"]))), drift="velocity" in d["target"])
            rows.append(row)
            print(f"{row['task']:>16} {row['rate_deg_s']:4.1f} deg/s t_c {row.get('t_c_s')} s "
                  f"drift={row['drift']}: success={row['success']} "
                  f"plan={row.get('planning_time_s', float('nan')):.2f} s "
                  f"|dp|={row.get('relative_position_m') or float('nan'):.2e} m "
                  f"|dv|={row.get('relative_velocity_m_s') or float('nan'):.2e} m/s"
                  + ("" if row["success"] else f"  [{row.get('reason')}]"), flush=True)
    times = [r["planning_time_s"] for r in rows if r.get("planning_time_s") is not None]
    load = os.getloadavg()
    summary = {"runs": len(rows), "successes": sum(bool(r["success"]) for r in rows),
               "median_planning_s": statistics.median(times) if times else None,
               "loadavg": load, "seed": a.seed}
    print(f"\n{summary['successes']}/{summary['runs']} plan and verify; planning median "
          f"{summary['median_planning_s']:.2f} s; load {load[0]:.2f} on {os.cpu_count()} cores")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"summary": summary, "rows": rows}, indent=1, default=str))
    return 0 if summary["successes"] == summary["runs"] else 1


if __name__ == "__main__":
    sys.exit(main())
