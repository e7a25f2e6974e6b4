"""The run directory (DESIGN.md): summary.json, trajectory.csv, scenario.toml, trees.npz.

A run directory is written into a temporary sibling and renamed into place at the end, so an
interrupted or failed write never leaves a half-written OUTDIR, and an existing one is only
replaced when asked (``overwrite``) and only once the new one is complete.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from ffplan.errors import OutputError
from ffplan.pipeline import PlanOutcome


def check_outdir(outdir: Path, overwrite: bool) -> None:
    """Refuse an existing non-empty OUTDIR unless ``overwrite``."""
    if outdir.exists() and not outdir.is_dir():
        raise OutputError(f"output path {outdir} exists and is not a directory")
    if outdir.is_dir() and any(outdir.iterdir()) and not overwrite:
        raise OutputError(f"output directory {outdir} exists and is not empty; "
                          "use --overwrite to replace it")


def trajectory_table(outcome: PlanOutcome) -> tuple[list[str], np.ndarray]:
    """Header and rows of trajectory.csv."""
    chaser = outcome.problem.chaser
    traj, rep = outcome.trajectory, outcome.replay
    n = chaser.n_joints
    planar = chaser.base == "planar"
    header = ["t"] + [f"theta_{i + 1}" for i in range(n)] + [f"dtheta_{i + 1}" for i in range(n)]
    header += [f"tau_{i + 1}" for i in range(n)]
    header += ["base_x", "base_y"] + ([] if planar else ["base_z"])
    header += ["base_yaw"] if planar else ["base_qx", "base_qy", "base_qz", "base_qw"]
    header += ["ee_x", "ee_y"] + ([] if planar else ["ee_z"])
    dim = 2 if planar else 3
    att = rep.att[:, None] if planar else rep.att
    rows = np.column_stack([traj.t, traj.theta, traj.dtheta, traj.tau,
                            rep.base_position[:, :dim], att, rep.ee_position[:, :dim]])
    return header, rows


def resolved_scenario(outcome: PlanOutcome) -> dict[str, Any]:
    """The scenario as run: overrides applied, paths absolute."""
    sc = outcome.problem.scenario
    raw = copy.deepcopy(sc.raw)
    robot = raw.setdefault("robot", {})
    if "urdf" in robot:
        robot["urdf"] = str(outcome.problem.chaser.urdf_path)
        robot.setdefault("base", outcome.problem.chaser.base)
    for ob, item in zip(sc.obstacles, raw.get("obstacles", []), strict=False):
        if ob.file is not None:
            item["file"] = str(ob.file)
    # every planner setting and base override as run (campaign grids override any of them)
    planner = raw.setdefault("planner", {})
    for key, value in dataclasses.asdict(sc.planner).items():
        if value is not None:
            planner[key] = list(value) if isinstance(value, tuple) else value
    for key in ("base_mass", "base_inertia", "base_mass_scale"):
        value = getattr(sc, key)
        if value is not None and not (key == "base_mass_scale" and value == 1.0):
            robot[key] = value
    return raw


def write_run(outcome: PlanOutcome, outdir: Path, overwrite: bool = False) -> Path:
    """Write the run directory atomically; returns its path."""
    outdir = Path(outdir)
    check_outdir(outdir, overwrite)
    outdir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{outdir.name}.", dir=outdir.parent))
    try:
        (tmp / "summary.json").write_text(json.dumps(outcome.summary, indent=2) + "\n")
        header, rows = trajectory_table(outcome)
        np.savetxt(tmp / "trajectory.csv", rows, delimiter=",", header=",".join(header),
                   comments="", fmt="%.17g")
        (tmp / "scenario.toml").write_bytes(tomli_w.dumps(resolved_scenario(outcome)).encode())
        trees = {}
        for name, tree in zip("ab", outcome.result.trees, strict=False):
            for key, arr in tree.arrays().items():
                trees[f"{name}_{key}"] = arr
        trees["pair"] = np.asarray(outcome.result.pair)
        trees["d_ab_history"] = np.asarray(outcome.result.d_ab_history, dtype=float)
        # allow_pickle spelled out at numpy's default only so that mypy does not check the
        # **trees values against that bool parameter (no array here is an object array)
        np.savez_compressed(tmp / "trees.npz", allow_pickle=True, **trees)
        if outdir.exists():
            backup = Path(tempfile.mkdtemp(prefix=f".{outdir.name}.old.", dir=outdir.parent))
            backup.rmdir()
            outdir.rename(backup)
            tmp.rename(outdir)
            shutil.rmtree(backup, ignore_errors=True)
        else:
            tmp.rename(outdir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return outdir


def read_run(outdir: Path) -> tuple[dict[str, Any], list[str], np.ndarray]:
    """summary.json, trajectory header and rows of a run directory."""
    outdir = Path(outdir)
    try:
        summary = json.loads((outdir / "summary.json").read_text())
        with open(outdir / "trajectory.csv") as fh:
            header = fh.readline().strip().split(",")
        rows = np.loadtxt(outdir / "trajectory.csv", delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as err:
        raise OutputError(f"{outdir} is not a readable run directory: {err}") from err
    return summary, header, rows
