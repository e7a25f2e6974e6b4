"""The zero-momentum map: compiled kernel against the NumPy reference, per chaser.

    python benchmarks/momentum_map.py                       # 20,000 configurations each
    python benchmarks/momentum_map.py --batch 5000 --json benchmarks/results/momentum_map.json

Every attitude integration of the optimiser (paths, loop-seed rotations, the continuous
proof's base rotation) goes through ``BatchKinematics.momentum_map``; this times it (CPU time,
best of ``--repeat``) on a batch of random joint positions within the limits and prints the
largest difference between the two.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from ffplan.robot import load_chaser
from ffplan.robot.kinematics import BatchKinematics

CHASERS = ("paper_planar_2dof", "ur5_chaser", "panda_chaser", "ur10_chaser")


def _best(fn, theta: np.ndarray, repeat: int) -> float:
    out = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn(theta)
        out = min(out, time.process_time() - t0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    rows = []
    print(f"load average {os.getloadavg()[0]:.2f}; batch {args.batch}; CPU s, best of "
          f"{args.repeat}")
    print(f"{'chaser':20s} {'compiled (ms)':>14s} {'NumPy (ms)':>11s} {'ratio':>6s} "
          f"{'max |diff|':>10s}")
    for name in CHASERS:
        chaser = load_chaser(name, load_visuals=False)
        kin = BatchKinematics(chaser.model)
        rng = np.random.default_rng(1)
        theta = rng.uniform(np.maximum(chaser.lower_limits, -np.pi),
                            np.minimum(chaser.upper_limits, np.pi),
                            size=(args.batch, chaser.n_joints))
        kin.momentum_map(theta[:2])  # compiled (or loaded from the cache) before timing
        fast = _best(kin.momentum_map, theta, args.repeat)
        slow = _best(kin.momentum_map_numpy, theta, args.repeat)
        diff = float(np.max(np.abs(kin.momentum_map(theta) - kin.momentum_map_numpy(theta))))
        rows.append({"chaser": name, "batch": args.batch, "compiled_s": fast,
                     "numpy_s": slow, "ratio": slow / fast, "max_abs_diff": diff})
        print(f"{name:20s} {1e3 * fast:14.1f} {1e3 * slow:11.1f} {slow / fast:6.1f} "
              f"{diff:10.1e}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"load": os.getloadavg()[0], "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
