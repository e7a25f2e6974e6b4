"""Scenario files (TOML) → a typed, validated :class:`Scenario` (docs/scenario.md).

Every problem is reported as a :class:`ScenarioError` naming the file and the key, and what is
valid. Paths inside the file are relative to the file. This is the only place a scenario is
validated: the modules take the options it builds as they are.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ffplan.bases import BASE_KINDS, BaseKind
from ffplan.errors import OptionError
from ffplan.planning.registry import names, traits
from ffplan.robot.bundled import BUNDLED_MODELS
from ffplan.scenario.fields import (
    BOUNDS,
    FieldReader,
    read_base_inertia,
    read_base_kind,
    read_obstacles,
    read_toml,
    read_urdf_path,
)
from ffplan.scenario.model import Scenario
from ffplan.scenario.settings import PLANNER_KEYS, PlannerSettings
from ffplan.scenario.target import CAPTURE_TOLERANCE_KEYS, TARGET_KEYS, read_capture

#: the keys of every section (``[planner]``'s from :data:`PLANNER_KEYS`)
SCENARIO_KEYS: dict[str, tuple[str, ...]] = {
    "robot": ("model", "urdf", "base", "end_effector", "base_mass", "base_inertia",
              "base_mass_scale"),
    "start": ("joints", "base_attitude"),
    "goal": ("end_effector", "end_effector_attitude", "joints", "base_attitude",
             "base_attitude_unwrapped", "capture_time", "capture_window"),
    "tolerance": ("end_effector", "base_attitude", *CAPTURE_TOLERANCE_KEYS),
    "target": TARGET_KEYS,
    "planner": tuple(PLANNER_KEYS),
    "limits": ("torque", "joint_velocity"),
    "trajectory": ("duration", "sample_dt", "timing"),
    "name": (),
    "description": (),
    "obstacles": (),
}


def _number(r: FieldReader, sect: str, key: str, default: Any) -> Any:
    return r.number(r.table(sect), sect, key, default, bound=BOUNDS[f"[{sect}] {key}"])


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises:
        ScenarioError: missing or malformed file, unknown keys, wrong types or lengths.
    """
    p = Path(path)
    return parse_scenario(read_toml(p, "scenario"), p)


def parse_scenario(data: dict[str, Any], path: Path | None = None) -> Scenario:
    """Validate a scenario given as a dict (the parsed TOML)."""
    r = FieldReader(path, data)
    _check_keys(r, data)
    base_dir = path.parent if path else Path.cwd()
    robot = _robot(r, base_dir)
    kind: BaseKind = robot["kind"]
    start_joints, start_att, goal = _start_and_goal(r, kind, captures="target" in data)
    limits = r.table("limits")
    torque = r.vector(limits, "limits", "torque", start_joints.size)
    if torque is not None and np.any(torque <= 0):
        raise r.fail("[limits] torque", "limits must be > 0")
    velocity = r.vector(limits, "limits", "joint_velocity", start_joints.size)
    if velocity is not None and np.any(velocity <= 0):
        raise r.fail("[limits] joint_velocity", "limits must be > 0 (rad/s)")
    obstacles = read_obstacles(r, data.get("obstacles", []), kind, base_dir)
    capture = read_capture(r, kind, obstacles)
    planner = read_planner(r, r.table("planner"))
    if capture.target is not None and "algorithm" not in r.table("planner"):
        # a moving target with no planner named: the (first) planner that plans one
        planner = planner.with_values(algorithm=next(
            name for name in names() if traits(name).moving_goals))
    _check_point_method(r, planner, obstacles)
    name = data.get("name", path.stem if path else "scenario")
    if not isinstance(name, str):
        raise r.fail("name", "expected a string")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise r.fail("description", "expected a string")
    return Scenario(
        path=path, name=name, model=robot["model"], base=robot["base"],
        end_effector=robot["end_effector"], base_mass=robot["base_mass"],
        base_inertia=robot["base_inertia"], base_mass_scale=robot["scale"],
        start_joints=start_joints, start_attitude=start_att, goal_end_effector=goal["ee"],
        goal_end_effector_attitude=goal["ee_att"], goal_joints=goal["joints"],
        goal_attitude=goal["att"], goal_attitude_unwrapped=goal["unwrapped"],
        goal_attitude_free=goal["free"],
        tol_end_effector_m=capture.tolerances.position_m if capture.tolerances else
        _number(r, "tolerance", "end_effector", 0.01),
        tol_attitude_deg=_number(r, "tolerance", "base_attitude", 0.5),
        obstacles=obstacles, planner=planner, torque_limits=torque,
        duration_s=_number(r, "trajectory", "duration", None),
        sample_dt_s=_number(r, "trajectory", "sample_dt", 0.0025),
        timing=_number(r, "trajectory", "timing", "uniform"), joint_velocity_limits=velocity,
        description=description, kind=kind, target=capture.target,
        capture_time_s=capture.capture_time_s, capture_tolerances=capture.tolerances,
        capture_window_s=capture.window_s,
    )


def _check_point_method(r: FieldReader, planner: PlannerSettings, obstacles: list[Any]
                        ) -> None:
    """The paper's point method (Algorithm 3) tests points against boxes only."""
    if planner.collision.method != "points":
        return
    other = sorted({ob.shape for ob in obstacles if ob.shape != "box"})
    if other:
        raise r.fail("[planner] collision", f"the point method (\"points\") checks box "
                     f"obstacles only, and this scenario has {', '.join(other)} obstacles; "
                     "use collision = \"coal\"")


def _check_keys(r: FieldReader, data: dict[str, Any]) -> None:
    for key in data:
        if key not in SCENARIO_KEYS:
            raise r.fail(f"[{key}]", f"unknown section; valid: {', '.join(sorted(SCENARIO_KEYS))}")
    for sect, keys in SCENARIO_KEYS.items():
        if keys and sect in data:
            for key in r.table(sect):
                if key not in keys:
                    raise r.fail(f"[{sect}] {key}",
                                 f"unknown key; valid: {', '.join(sorted(keys))}")


def _robot(r: FieldReader, base_dir: Path) -> dict[str, Any]:
    """``[robot]``: the model (bundled name or URDF), base kind, frame, overrides."""
    robot = r.table("robot")
    if "urdf" in robot and "model" in robot:
        raise r.fail("[robot]", "give either model or urdf, not both")
    if "urdf" in robot:
        if not isinstance(robot["urdf"], str) or not robot["urdf"]:
            raise r.fail("[robot] urdf", "expected a path string")
        model = read_urdf_path(r, base_dir, robot["urdf"])
    elif "model" in robot:
        model = robot["model"]
        if model not in BUNDLED_MODELS:
            raise r.fail("[robot] model", f"unknown model {model!r}; bundled models are: "
                         f"{', '.join(sorted(BUNDLED_MODELS))} (or give urdf = ...)")
    else:
        raise r.fail("[robot]", "missing model (a bundled name) or urdf (a path)")
    base = robot.get("base")
    if base is not None and base not in BASE_KINDS:
        raise r.fail("[robot] base", f"expected one of {', '.join(map(repr, BASE_KINDS))}, "
                     f"got {base!r}")
    ee = robot.get("end_effector")
    if ee is not None and not isinstance(ee, str):
        raise r.fail("[robot] end_effector", "expected a frame name")
    kind = read_base_kind(r, model, base)
    return {
        "model": model, "base": base, "end_effector": ee, "kind": kind,
        "base_mass": _number(r, "robot", "base_mass", None),
        "scale": _number(r, "robot", "base_mass_scale", 1.0),
        "base_inertia": read_base_inertia(r, robot.get("base_inertia"), kind),
    }


def _start_and_goal(r: FieldReader, kind: BaseKind, captures: bool
                    ) -> tuple[Any, Any, dict[str, Any]]:
    """``[start]`` and ``[goal]``; a planar goal attitude is the turn nearest the start's.

    ``captures``: a ``[target]`` is given, whose grasp frame is the end effector's goal.

    With ``[goal] base_attitude_unwrapped = true`` a planar goal yaw is the turn as written
    (2π: one full turn anticlockwise).
    """
    n_att, dim = kind.io.n_interface, kind.workspace_dim
    start = r.table("start")
    start_joints = r.vector(start, "start", "joints", required=True)
    start_att = r.vector(start, "start", "base_attitude", n_att, angles=True)
    start_att = start_att if start_att is not None else np.zeros(n_att)
    goal = r.table("goal")
    ee = r.vector(goal, "goal", "end_effector", dim)
    ee_att = r.vector(goal, "goal", "end_effector_attitude", n_att, angles=True)
    joints = r.vector(goal, "goal", "joints")
    if ee is None and joints is None and not captures:
        raise r.fail("[goal]", "give end_effector (a position) or joints")
    if ee is not None and joints is not None:
        raise r.fail("[goal] joints", "give end_effector (solved by inverse kinematics) or "
                     "joints, not both (the joints fix the end effector)")
    if joints is not None and ee_att is not None:
        raise r.fail("[goal] end_effector_attitude", "needs [goal] end_effector, not joints "
                     "(the joints fix the end effector's attitude)")
    att = r.vector(goal, "goal", "base_attitude", n_att, required=not captures, angles=True)
    free = att is None  # a capture's satellite attitude at t_c may be left free
    att = start_att.copy() if att is None else att
    assert start_joints is not None
    if joints is not None and joints.shape != start_joints.shape:
        raise r.fail("[goal] joints", f"expected {start_joints.size} values like [start] joints")
    unwrapped = goal.get("base_attitude_unwrapped", False)
    if not isinstance(unwrapped, bool):
        raise r.fail("[goal] base_attitude_unwrapped", f"expected true or false, got {unwrapped!r}")
    if unwrapped and not kind.io.counts_turns:
        raise r.fail("[goal] base_attitude_unwrapped", "planar bases only (a 3D attitude is "
                     "a rotation, with no count of turns)")
    if not unwrapped:
        att = kind.io.goal_interface(att, start_att)
    return start_joints, start_att, {"ee": ee, "ee_att": ee_att, "joints": joints, "att": att,
                                     "unwrapped": unwrapped, "free": free}


def read_planner(r: FieldReader, table: dict[str, Any]) -> PlannerSettings:
    """``[planner]``: every key set as :data:`PLANNER_KEYS` says, checked by its options."""
    settings = PlannerSettings()
    for key in PLANNER_KEYS:
        if key in table:
            try:  # the options check their own fields (bounds, an even k_rk, a known method)
                settings = settings.with_values(**{key: table[key]})
            except OptionError as err:
                raise r.fail(f"[planner] {key}", err.message) from err
    return settings
