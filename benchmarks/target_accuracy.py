"""Accuracy and cost of the tumbling target's integration (ffplan.target.tumble), per step size.

For a 5°/s spin about an oblique axis over 60 s:
- an axisymmetric body (I = diag(3, 3, 5) kg·m²) against its closed form
  R(t) = exp([L]× t / I_t)·R0·exp([e3]× ν t), ν = (I_t − I_a) ω_3 / I_t: the largest attitude
  error (rad) and body-rate error (rad/s);
- a triaxial body (principal moments 2, 3, 4 kg·m², axes turned): the largest relative drift
  of the inertial angular momentum R·I·ω_b and of the kinetic energy;
- the nodes integrated and the time they take (the machine's load printed beside it).

    python benchmarks/target_accuracy.py [--json benchmarks/results/target_accuracy.json]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ffplan.target import TargetMotion, tumble

ROOT = Path(__file__).resolve().parents[1]
SPIN = np.deg2rad(5.0) * np.array([0.6, -0.48, 0.64])  # rad/s in CS_ine, |ω| = 5°/s
R0 = Rotation.from_euler("ZYX", [0.3, -0.4, 0.7]).as_matrix()
TIMES = np.linspace(0.0, 60.0, 6001)


def _exp(x: np.ndarray) -> np.ndarray:
    return Rotation.from_rotvec(x).as_matrix()


def axisymmetric_errors(step_rad: float) -> tuple[float, float]:
    """Largest attitude error (rad) and body-rate error (rad/s) against the closed form."""
    It, Ia = 3.0, 5.0
    inertia = np.diag([It, It, Ia])
    motion = TargetMotion(np.zeros(3), R0, SPIN, inertia=inertia, step_rad=step_rad)
    _, R = motion.pose(TIMES)
    omega_b = motion.body_rate(TIMES)
    w_b0 = R0.T @ SPIN
    L = R0 @ inertia @ w_b0
    nu = (It - Ia) * w_b0[2] / It
    exact = np.einsum("nij,jk,nkl->nil", _exp(TIMES[:, None] * L / It), R0,
                      _exp(TIMES[:, None] * nu * np.array([0.0, 0.0, 1.0])))
    att = float(np.max(np.linalg.norm(
        Rotation.from_matrix(np.einsum("nji,njk->nik", exact, R)).as_rotvec(), axis=1)))
    exact_wb = np.einsum("nji,j->ni", exact, L) / It - (Ia - It) / It * w_b0[2] * np.eye(3)[2]
    return att, float(np.abs(omega_b - exact_wb).max())


def triaxial_drift(step_rad: float) -> dict[str, float]:
    """Largest relative drift of R·I·ω_b and of the energy; nodes and their time."""
    axes = Rotation.from_euler("ZYX", [0.2, 0.5, -0.1]).as_matrix()
    inertia = axes @ np.diag([2.0, 3.0, 4.0]) @ axes.T
    t0 = time.perf_counter()
    motion = TargetMotion(np.zeros(3), R0, SPIN, inertia=inertia, step_rad=step_rad)
    _, R = motion.pose(TIMES)
    seconds = time.perf_counter() - t0
    omega_b = motion.body_rate(TIMES)
    L = np.einsum("nij,jk,nk->ni", R, inertia, omega_b)
    E = 0.5 * np.einsum("ni,ij,nj->n", omega_b, inertia, omega_b)
    return {"momentum_rel": float(np.abs(L - L[0]).max() / np.linalg.norm(L[0])),
            "energy_rel": float(np.abs(E - E[0]).max() / E[0]),
            "nodes": len(motion._tumble._nodes) if motion._tumble else 0, "seconds": seconds}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/target_accuracy.json")
    args = ap.parse_args()
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; 5°/s spin, 60 s")
    print(f"{'step_rad':>9} {'attitude err':>12} {'rate err':>10} {'|ΔL|/|L|':>10} "
          f"{'|ΔE|/E':>10} {'nodes':>6} {'time (s)':>9}")
    rows = []
    for step in (2 * tumble.STEP_RAD, tumble.STEP_RAD, tumble.STEP_RAD / 2):
        att, rate = axisymmetric_errors(step)
        drift = triaxial_drift(step)
        rows.append({"step_rad": step, "attitude_err_rad": att, "rate_err_rad_s": rate,
                     **drift})
        print(f"{step:>9.3g} {att:>12.2e} {rate:>10.2e} {drift['momentum_rel']:>10.2e} "
              f"{drift['energy_rel']:>10.2e} {drift['nodes']:>6} {drift['seconds']:>9.3f}"
              + ("  (default)" if step == tumble.STEP_RAD else ""))
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"load": load, "rows": rows}, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
