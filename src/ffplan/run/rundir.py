"""The run directory (docs/run-directory.md): summary, trajectory, scenario, trees, model.

A run directory is self-contained: ``model.urdf`` is the model planned with (base overrides
applied), ``scenario.toml`` refers to it and to copies of its mesh obstacles by relative paths,
so the directory verifies, replays and draws wherever it is copied. It is written into a
temporary sibling reserved before planning (:mod:`ffplan.run.outdir`) and swapped into place at the
end, so an interrupted or failed write never leaves a half-written OUTDIR, and an existing run
directory is only replaced when asked (``overwrite``) and only once the new one is complete.
"""

from __future__ import annotations

import dataclasses
import io
import json
import shutil
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from ffplan.errors import OutputError
from ffplan.planning import FieldRecord, Solution, TreeRecord
from ffplan.robot.model_copy import MESH_DIR, MODEL_FILE, ModelCopy, model_copy
from ffplan.run.outdir import OutputLocation, reserve_outdir
from ffplan.run.plan import PlanOutcome
from ffplan.run.reader import read_run_bytes
from ffplan.run.records import ModelSource
from ffplan.run.summary import RunSummary
from ffplan.scenario.model import scenario_toml


def trajectory_table(outcome: PlanOutcome) -> tuple[list[str], np.ndarray]:
    """Header and rows of trajectory.csv (docs/run-directory.md)."""
    chaser = outcome.problem.chaser
    kind = chaser.kind
    traj, rep = outcome.trajectory, outcome.replay
    n = chaser.n_joints
    axes = "xyz"[: kind.workspace_dim]
    header = ["t"] + [f"theta_{i + 1}" for i in range(n)] + [f"dtheta_{i + 1}" for i in range(n)]
    header += [f"tau_{i + 1}" for i in range(n)]
    header += [f"base_{a}" for a in axes] + kind.io.csv_columns() + [f"ee_{a}" for a in axes]
    dim = kind.workspace_dim
    rows = np.column_stack([traj.t, traj.theta, traj.dtheta, traj.tau,
                            rep.base_position[:, :dim], kind.io.csv_values(rep.att),
                            rep.ee_position[:, :dim]])
    return header, rows


_OVERRIDES = ("base_mass", "base_inertia", "base_mass_scale")


def model_source(outcome: PlanOutcome) -> ModelSource:
    """Where model.urdf came from: the scenario's model and the base overrides it applies."""
    sc = outcome.problem.scenario
    source: dict[str, Any] = {"model": sc.model}
    for key in _OVERRIDES:
        value = getattr(sc, key)
        if value is not None and not (key == "base_mass_scale" and value == 1.0):
            source[key] = value
    return ModelSource.from_json(source, "model source")


def obstacle_copies(outcome: PlanOutcome) -> dict[Path, str]:
    """Mesh obstacle file → its run-directory relative copy."""
    copies: dict[Path, str] = {}
    for k, ob in enumerate(outcome.problem.scenario.obstacles):
        if ob.file is not None and ob.file not in copies:
            copies[ob.file] = f"{MESH_DIR}/obstacle_{k + 1}_{ob.file.name}"
    return copies


def resolved_scenario(outcome: PlanOutcome) -> dict[str, Any]:
    """The scenario as run: every planner setting, the run directory's own files.

    ``[robot]`` names ``model.urdf`` (base overrides applied in it, so none is repeated here)
    and mesh obstacles name their copies, by paths relative to the run directory.
    """
    sc, chaser = outcome.problem.scenario, outcome.problem.chaser
    table = scenario_toml(sc)
    table["robot"] = {"urdf": MODEL_FILE, "base": chaser.kind.name,
                      "end_effector": chaser.end_effector_frame}
    copies = obstacle_copies(outcome)
    for ob, item in zip(sc.obstacles, table["obstacles"], strict=True):
        if ob.file is not None:
            item["file"] = copies[ob.file]
    return table


def write_run(outcome: PlanOutcome, outdir: Path, overwrite: bool = False,
              location: OutputLocation | None = None) -> Path:
    """Write the run directory atomically; returns its path.

    Args:
        outcome: the plan.
        outdir: the run directory.
        overwrite: replace an existing run directory.
        location: OUTDIR as reserved before planning (:func:`ffplan.run.outdir.reserve_outdir`);
            reserved here when not given.

    Raises:
        OutputError: OUTDIR cannot or must not be written (nothing is left behind).
    """
    location = location or reserve_outdir(Path(outdir), overwrite)
    try:
        _write_files(outcome, location.tmp)
        return location.install()
    except OSError as err:
        location.abandon()
        raise OutputError(f"cannot write the run directory {outdir}: {err.strerror or err}"
                          ) from err
    except BaseException:
        location.abandon()
        raise


def _write_files(outcome: PlanOutcome, tmp: Path) -> None:
    model: ModelCopy = model_copy(outcome.problem.chaser)
    summary = dataclasses.replace(outcome.summary, model_urdf=MODEL_FILE,
                                  model_source=model_source(outcome))
    (tmp / "summary.json").write_text(json.dumps(summary.to_json(), indent=2) + "\n")
    (tmp / MODEL_FILE).write_text(model.urdf_text, encoding="utf-8")
    copies = {rel: src for src, rel in obstacle_copies(outcome).items()} | model.files
    for rel, src in copies.items():
        (tmp / rel).parent.mkdir(exist_ok=True)
        shutil.copyfile(src, tmp / rel)
    header, rows = trajectory_table(outcome)
    np.savetxt(tmp / "trajectory.csv", rows, delimiter=",", header=",".join(header),
               comments="", fmt="%.17g")
    (tmp / "scenario.toml").write_bytes(tomli_w.dumps(resolved_scenario(outcome)).encode())
    trees = tree_arrays(outcome.solution)
    # allow_pickle spelled out at numpy's default only so that mypy does not check the
    # **trees values against that bool parameter (no array here is an object array)
    np.savez_compressed(tmp / "trees.npz", allow_pickle=True, **trees)


def tree_arrays(solution: Solution) -> dict[str, np.ndarray]:
    """The arrays of trees.npz.

    Each tree's states, parents and controls (``a_*``, ``b_*``), a planner's motion (APF) as
    one branch, the closest pair and the history of d_AB.
    """
    arrays: dict[str, np.ndarray] = {}
    trees, field = solution.record(TreeRecord), solution.record(FieldRecord)
    for name, tree in zip("ab", trees.trees if trees is not None else [], strict=False):
        for key, arr in tree.arrays().items():
            arrays[f"{name}_{key}"] = arr
    if trees is None and field is not None:
        m = field.states.shape[0]
        arrays["a_states"] = field.states
        arrays["a_parents"] = np.arange(-1, m - 1, dtype=np.int64)
        arrays["a_controls"] = np.vstack([np.zeros((1, field.controls.shape[1])),
                                          field.controls])
        arrays["pair"] = np.array([m - 1, -1])  # the motion's end, as a one-tree planner's
    else:
        arrays["pair"] = np.asarray(trees.pair if trees is not None else (-1, -1))
    history = trees.d_ab_history if trees is not None else []
    arrays["d_ab_history"] = np.asarray(history, dtype=float)
    return arrays


def read_run(outdir: Path) -> tuple[RunSummary, list[str], np.ndarray]:
    """summary.json, trajectory header and rows of a run directory.

    Both files must be the run directory's own (:func:`ffplan.run.reader.run_file`).

    Raises:
        OutputError: a file is missing, unreadable or leads outside the run directory,
            summary.json is not an object, or trajectory.csv has no samples, ragged rows or
            non-numbers (named by line and column, never by their text).
    """
    outdir = Path(outdir)
    csv = outdir / "trajectory.csv"
    try:
        summary = json.loads(read_run_bytes(outdir, "summary.json"))
        header, rows = _parse_trajectory(read_run_bytes(outdir, "trajectory.csv"), csv)
    except UnicodeDecodeError as err:
        raise OutputError(f"{outdir} is not a readable run directory: a file that is not "
                          "UTF-8 text") from err
    except ValueError as err:  # json's messages give line and column only
        raise OutputError(f"{outdir} is not a readable run directory: {err}") from err
    record = RunSummary.from_json(summary, str(outdir / "summary.json"))
    if rows.shape[0] < 2 or rows.shape[1] != len(header) or header[0] != "t":
        raise OutputError(f"{csv}: not an ffplan trajectory (a header t,theta_1,... and at "
                          f"least 2 rows of {len(header)} numbers; got {rows.shape[0]} rows)")
    if not np.all(np.isfinite(rows)):
        raise OutputError(f"{csv}: holds values that are not finite numbers")
    if not np.all(np.diff(rows[:, 0]) > 0.0):
        raise OutputError(f"{csv}: the times (column t) do not increase from row to row")
    return record, header, rows


def _parse_trajectory(data: bytes, csv: Path) -> tuple[list[str], np.ndarray]:
    """Header and rows of trajectory.csv; a bad cell is named by its line and column."""
    text = data.decode("utf-8")
    lines = text.splitlines()
    header = lines[0].strip().split(",") if lines else []
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # numpy warns about an empty file on stderr
            return header, np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)
    except ValueError:
        pass  # numpy's message quotes the text of the cell: find the cell instead
    for i, line in enumerate(lines[1:], start=2):
        cells = line.split("#")[0].split(",")
        if not line.split("#")[0].strip():
            continue
        if len(cells) != len(header):
            raise OutputError(f"{csv.parent} is not a readable run directory: {csv.name} line "
                              f"{i} has {len(cells)} values, its header {len(header)}")
        for j, cell in enumerate(cells):
            try:
                float(cell)
            except ValueError:
                raise OutputError(f"{csv}: line {i}, column {j + 1}: not a number") from None
    raise OutputError(f"{csv}: not a table of numbers")


def trajectory_columns(csv: Path, header: list[str], rows: np.ndarray, names: list[str]
                       ) -> np.ndarray:
    """The named columns of trajectory.csv rows.

    Raises:
        OutputError: a column is missing (a trajectory of another robot or not ffplan's).
    """
    col = {h: i for i, h in enumerate(header)}
    missing = [c for c in names if c not in col]
    if missing:
        raise OutputError(f"{csv}: missing columns {', '.join(missing)} (the trajectory of "
                          "another robot?)")
    return rows[:, [col[c] for c in names]]
