"""Candidate propagations per second: one-by-one (per-call pin.aba) vs the planner's batched
BatchPropagator (planar chaser: compiled rows on the 2D ABA kernel; 3D arms: pin.abaInParallel
per RK4 stage).

One "candidate propagation" is one extension of Algorithm 2 under one control: k_RK RK4 steps
of eq. 17 (4 forward-dynamics evaluations each), bang-bang then damping. The batched column
also gives the process CPU time per evaluation (less sensitive to other jobs on the machine
than the wall time). Prints a table and writes JSON.

    python benchmarks/propagation.py [--batch 1024] [--threads 2] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffplan.dynamics.propagation import BatchPropagator, BatchState, bang_bang_signs
from ffplan.robot import load_chaser
from ffplan.robot.chaser import ChaserModel

ROOT = Path(__file__).resolve().parents[1]
K_RK, T_RK = 10, 0.01


def one_by_one(chaser: ChaserModel, theta: np.ndarray, signs: np.ndarray, u: float, g: float
               ) -> float:
    """The naive loop: per candidate, per RK4 stage, one pin.aba call from Python."""
    model, data = chaser.model, chaser.model.createData()
    nvb = chaser.nv_base
    q = chaser.neutral_q(theta[0])
    t0 = time.perf_counter()
    for k in range(signs.shape[0]):
        q[chaser.nq_base:] = theta[k]
        v = np.zeros(model.nv)
        for step in range(K_RK):
            def f(q_: np.ndarray, v_: np.ndarray, step: int = step, k: int = k) -> np.ndarray:
                tau = np.zeros(model.nv)
                tau[nvb:] = signs[k] * u if step < K_RK // 2 else g * v_[nvb:]
                return pin.aba(model, data, q_, v_, tau)
            h = T_RK
            a1 = f(q, v)
            v2 = v + 0.5 * h * a1
            a2 = f(pin.integrate(model, q, 0.5 * h * v), v2)
            v3 = v + 0.5 * h * a2
            a3 = f(pin.integrate(model, q, 0.5 * h * v2), v3)
            v4 = v + h * a3
            a4 = f(pin.integrate(model, q, h * v3), v4)
            q = pin.integrate(model, q, h / 6.0 * (v + 2 * v2 + 2 * v3 + v4))
            v = v + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
    return (time.perf_counter() - t0) / signs.shape[0]


def batched(chaser: ChaserModel, theta: np.ndarray, signs: np.ndarray, u: float, g: float,
            threads: int) -> tuple[float, float, str]:
    """Wall and CPU seconds per candidate, and the engine's name."""
    prop = BatchPropagator(chaser, n_threads=threads)
    B = signs.shape[0]
    nv = chaser.model.nv
    att = np.zeros((B, 1)) if chaser.base == "planar" else np.tile([0, 0, 0, 1.0], (B, 1))
    state = BatchState(theta.copy(), np.zeros((B, nv)), att)
    dt = np.full(B, T_RK)
    prop.propagate(state, signs, dt, K_RK, u, g)  # warm-up
    reps = 3
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(reps):
        prop.propagate(state, signs, dt, K_RK, u, g)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    engine = "2D ABA rows" if prop.planar_bodies is not None else "abaInParallel"
    return wall / (reps * B), cpu / (reps * B), engine


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=1024, help="candidates per batched call")
    ap.add_argument("--naive", type=int, default=64, help="candidates timed one by one")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/propagation.json")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    rows = []
    print(f"{'model':<20} {'nv':>3} {'one-by-one (cand/s)':>20} {'batched (cand/s)':>17} "
          f"{'speed-up':>8} {'µs per ABA (batched)':>21} {'CPU µs per ABA':>15} {'engine':>14}")
    for name, u, g in (("paper_planar_2dof", 0.5, -5.0), ("ur5_chaser", 2.0, -2.0),
                       ("panda_chaser", 2.0, -1.0)):
        chaser = load_chaser(name, load_visuals=False)
        n = chaser.n_joints
        lo, hi = np.maximum(chaser.lower_limits, -3), np.minimum(chaser.upper_limits, 3)
        theta = rng.uniform(lo, hi, size=(args.batch, n))
        signs = bang_bang_signs(n)[rng.integers(0, 2**n, size=args.batch)]
        naive = one_by_one(chaser, theta[: args.naive], signs[: args.naive], u, g)
        fast, fast_cpu, engine = batched(chaser, theta, signs, u, g, args.threads)
        row = {"model": name, "nv": chaser.model.nv, "one_by_one_per_s": 1.0 / naive,
               "batched_per_s": 1.0 / fast, "speedup": naive / fast,
               "us_per_aba_batched": fast / (4 * K_RK) * 1e6,
               "cpu_us_per_aba_batched": fast_cpu / (4 * K_RK) * 1e6, "engine": engine,
               "batch": args.batch, "threads": args.threads}
        rows.append(row)
        print(f"{name:<20} {row['nv']:>3} {row['one_by_one_per_s']:>20.0f} "
              f"{row['batched_per_s']:>17.0f} {row['speedup']:>8.1f} "
              f"{row['us_per_aba_batched']:>21.2f} {row['cpu_us_per_aba_batched']:>15.2f} "
              f"{engine:>14}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"k_rk": K_RK, "t_rk": T_RK, "rows": rows,
                                     "load_average": list(os.getloadavg())}, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
