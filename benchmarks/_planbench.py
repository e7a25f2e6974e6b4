"""Shared by the benchmarks: grow the trees of a scenario and time the split (plan_paper.py,
plan_3d.py); plan a scenario with ``ffplan plan`` and hash its trajectory (same_plans.py,
core_count.py)."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from ffplan.planning import BiRRTPlanner, TreeRecord
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import load_problem

ROOT = Path(__file__).resolve().parents[1]
HEADER = (f"{'scenario':<16} {'N/tree':>7} {'wall (s)':>8} {'vert/s/tree':>11} {'dyn (s)':>8} "
          f"{'NN (s)':>7} {'coll (s)':>8} {'other (s)':>9} {'µs/vert':>8} {'iters':>7} "
          f"{'d_AB':>8}")


def grow(scenario: Path, n_vertices: int, seed: int = 1, n_threads: int | None = None,
         **overrides: Any) -> dict[str, Any]:
    """Plan the trees only (no trajectory) and return the timing split (``n_threads``: the
    batched calls' threads, None: ffplan's default, one)."""
    sc = load_scenario(scenario).with_overrides(n_vertices=n_vertices, seed=seed, **overrides)
    problem = load_problem(sc, n_threads)
    p = sc.planner
    t0, c0 = time.perf_counter(), time.process_time()
    r = BiRRTPlanner(p.tree).solve(problem)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    t = r.timings
    trees = r.record(TreeRecord)
    assert trees is not None
    n_total = sum(trees.sizes)
    return {
        "scenario": sc.name, "n_vertices": n_vertices, "seed": seed, "wall_s": wall,
        "cpu_s": cpu,  # process time: less sensitive than the wall time to other jobs
        "vertices_per_s_per_tree": n_total / 2 / wall, "dynamics_s": t.dynamics,
        "nearest_s": t.nearest, "collision_s": t.collision,
        "other_s": wall - t.dynamics - t.nearest - t.collision,
        "us_per_vertex": wall / n_total * 1e6, "iterations": r.iterations, "d_ab": trees.d_ab,
        "n_ab": trees.n_ab, "trees_sha256": trees_sha256(trees.trees),
        "n_controls": problem.system.n_controls, "batch_size": p.tree.batch_size,
        "aba_evaluations": problem.system.propagator.evaluations,
        "threads": problem.system.propagator.n_threads,
    }


def trees_sha256(trees: list[Any]) -> str:
    """sha256 of the trees' vertices and parent links: the same trees, the same hash."""
    h = hashlib.sha256()
    for tree in trees:
        h.update(tree.nn.states[: tree.size].tobytes())
        h.update(tree.parents[: tree.size].tobytes())
    return h.hexdigest()


def grow_median(scenario: Path, n_vertices: int, seed: int, repeat: int, **overrides: Any
                ) -> dict[str, Any]:
    """:func:`grow` ``repeat`` times (the same seed, so the same trees); the run of median wall
    time, with every wall time in ``walls_s`` (a shared 2-core machine varies by ~10 %)."""
    runs = sorted((grow(scenario, n_vertices, seed, **overrides) for _ in range(repeat)),
                  key=lambda r: r["wall_s"])
    row = runs[(len(runs) - 1) // 2]
    row["walls_s"] = [r["wall_s"] for r in runs]
    return row


def line(row: dict[str, Any]) -> str:
    return (f"{row['scenario']:<16} {row['n_vertices']:>7} {row['wall_s']:>8.2f} "
            f"{row['vertices_per_s_per_tree']:>11.0f} {row['dynamics_s']:>8.2f} "
            f"{row['nearest_s']:>7.2f} {row['collision_s']:>8.2f} {row['other_s']:>9.2f} "
            f"{row['us_per_vertex']:>8.1f} {row['iterations']:>7} {row['d_ab']:>8.4f}")


def write(path: Path, rows: list[dict[str, Any]]) -> None:
    from ffplan.versions import versions

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"rows": rows, "versions": versions()}, indent=2))
    print(f"wrote {path}")


def plan_sha256(scenario: Path, out: Path, *, prefix: tuple[str, ...] = (),
                src: Path | None = None) -> str | None:
    """sha256 of trajectory.csv of ``ffplan plan SCENARIO -o OUT`` (None: nothing written).

    Args:
        scenario: the scenario file (the paper scenario is planned with ``--planner optimize``:
            its bi-RRT trees take minutes).
        out: the run directory to write.
        prefix: a command to run ffplan under (``("taskset", "-c", "0")``).
        src: another checkout's ``src/`` to import ffplan from (``PYTHONPATH``), else the
            installed one.
    """
    extra = ["--planner", "optimize"] if scenario.stem == "paper_planar" else []
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    done = subprocess.run([*prefix, sys.executable, "-m", "ffplan", "plan", str(scenario), "-o",
                           str(out), "--quiet", *extra], env=env,
                          cwd=src.parent if src is not None else ROOT, capture_output=True,
                          text=True)
    csv = out / "trajectory.csv"
    if done.returncode not in (0, 1) or not csv.is_file():
        return None
    return hashlib.sha256(csv.read_bytes()).hexdigest()
