"""Scenario files (TOML) → a typed, validated :class:`Scenario` (the contract in DESIGN.md).

Every problem is reported as a :class:`ScenarioError` naming the file and the key, and what is
valid. Paths inside the file are relative to the file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ffplan._types import FloatArray
from ffplan.bases import BASE_KINDS
from ffplan.collision.obstacles import Obstacle
from ffplan.robot.bundled import BUNDLED_MODELS
from ffplan.scenario_fields import (
    FieldReader,
    read_base_inertia,
    read_base_kind,
    read_obstacles,
    read_toml,
    read_urdf_path,
)

__all__ = ["PLANNERS", "PlannerSettings", "Scenario", "load_scenario", "parse_scenario",
           "read_toml"]

PLANNERS = ("birrt", "rrt", "apf", "optimize")
#: RK4 steps per extension beyond which a plan is refused (the paper uses 10)
MAX_K_RK = 10_000
COLLISION_METHODS = ("coal", "points")

_SECTIONS = {
    "robot": {"model", "urdf", "base", "end_effector", "base_mass", "base_inertia",
              "base_mass_scale"},
    "start": {"joints", "base_attitude"},
    "goal": {"end_effector", "end_effector_attitude", "joints", "base_attitude"},
    "tolerance": {"end_effector", "base_attitude"},
    "planner": {"algorithm", "n_vertices", "k_rk", "t_rk", "k_bi", "u_rrt", "g_rrt", "h_rrt",
                "zeta", "seed", "collision", "batch_size", "smoothing_window",
                "attitude_range_deg", "joint_rate_range", "self_collision", "control_subset",
                "exact_arrival", "rrt_n_vertices", "clearance"},
    "limits": {"torque"},
    "trajectory": {"duration", "sample_dt"},
    "name": set(),
    "description": set(),
    "obstacles": set(),
}


@dataclass(frozen=True)
class PlannerSettings:
    """The ``[planner]`` table (units as in the scenario file)."""

    algorithm: str = "birrt"
    n_vertices: int = 50_000
    k_rk: int = 10
    t_rk: float = 0.01
    k_bi: int = 2
    u_rrt: float = 0.5
    g_rrt: float = -5.0
    h_rrt: int = 10
    zeta: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 1.0)
    seed: int = 1
    collision: str = "coal"
    batch_size: int = 32
    smoothing_window: int = 25
    attitude_range_deg: float = 60.0
    joint_rate_range: float = 1.0
    self_collision: bool | None = None
    control_subset: int = 0
    exact_arrival: bool = True
    rrt_n_vertices: int | None = None
    clearance: float = 0.005


@dataclass(frozen=True)
class Scenario:
    """A planning problem: robot, start, goal, tolerances, obstacles, planner settings."""

    path: Path | None
    name: str
    model: str
    base: str | None
    end_effector: str | None
    base_mass: float | None
    base_inertia: float | list[float] | None
    base_mass_scale: float
    start_joints: FloatArray
    start_attitude: FloatArray
    goal_end_effector: FloatArray | None
    goal_end_effector_attitude: FloatArray | None
    goal_joints: FloatArray | None
    goal_attitude: FloatArray
    tol_end_effector_m: float
    tol_attitude_deg: float
    obstacles: list[Obstacle]
    planner: PlannerSettings
    torque_limits: FloatArray | None = None
    duration_s: float | None = None
    sample_dt_s: float = 0.0025
    raw: dict[str, Any] = field(default_factory=dict)

    def with_overrides(self, **planner: Any) -> Scenario:
        """A copy with ``[planner]`` fields replaced (None values are ignored)."""
        kept = {k: v for k, v in planner.items() if v is not None}
        return replace(self, planner=replace(self.planner, **kept))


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
    for key in data:
        if key not in _SECTIONS:
            raise r.fail(f"[{key}]", f"unknown section; valid: {', '.join(sorted(_SECTIONS))}")
    for sect, keys in _SECTIONS.items():
        if keys and sect in data:
            for key in r.table(sect):
                if key not in keys:
                    raise r.fail(f"[{sect}] {key}",
                                 f"unknown key; valid: {', '.join(sorted(keys))}")
    robot = r.table("robot")
    base_dir = path.parent if path else Path.cwd()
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
    base_mass = r.number(robot, "robot", "base_mass", None, positive=True)
    scale = r.number(robot, "robot", "base_mass_scale", 1.0, positive=True)
    kind = read_base_kind(r, model, base)
    planar = kind.tangent_dim == 1
    base_inertia = read_base_inertia(r, robot.get("base_inertia"), planar)
    n_att = 1 if planar else 3
    dim = 2 if planar else 3

    start = r.table("start")
    start_joints = r.vector(start, "start", "joints", required=True)
    start_att = r.vector(start, "start", "base_attitude", n_att)
    goal = r.table("goal")
    goal_ee = r.vector(goal, "goal", "end_effector", dim)
    goal_ee_att = r.vector(goal, "goal", "end_effector_attitude", 1 if planar else 3)
    goal_joints = r.vector(goal, "goal", "joints")
    if goal_ee is None and goal_joints is None:
        raise r.fail("[goal]", "give end_effector (a position) or joints")
    if goal_ee is not None and goal_joints is not None:
        raise r.fail("[goal] joints", "give end_effector (solved by inverse kinematics) or "
                     "joints, not both (the joints fix the end effector)")
    if goal_joints is not None and goal_ee_att is not None:
        raise r.fail("[goal] end_effector_attitude", "needs [goal] end_effector, not joints "
                     "(the joints fix the end effector's attitude)")
    goal_att = r.vector(goal, "goal", "base_attitude", n_att, required=True)
    assert start_joints is not None and goal_att is not None
    if planar:  # the same attitude, the turn nearest to the start's (|Δψ| ≤ π)
        start_yaw = 0.0 if start_att is None else float(start_att[0])
        goal_att = np.array([start_yaw + math.remainder(float(goal_att[0]) - start_yaw,
                                                        2.0 * math.pi)])
    if goal_joints is not None and goal_joints.shape != start_joints.shape:
        raise r.fail("[goal] joints", f"expected {start_joints.size} values like [start] joints")

    tol = r.table("tolerance")
    tol_ee = r.number(tol, "tolerance", "end_effector", 0.01, positive=True)
    tol_att = r.number(tol, "tolerance", "base_attitude", 0.5, positive=True)

    obstacles = read_obstacles(r, data.get("obstacles", []), planar, base_dir)
    planner = _planner(r, r.table("planner"))
    limits = r.table("limits")
    torque = r.vector(limits, "limits", "torque", start_joints.size)
    if torque is not None and np.any(torque <= 0):
        raise r.fail("[limits] torque", "limits must be > 0")
    traj = r.table("trajectory")
    duration = r.number(traj, "trajectory", "duration", None, positive=True)
    sample_dt = r.number(traj, "trajectory", "sample_dt", 0.0025, positive=True)
    name = data.get("name", path.stem if path else "scenario")
    if not isinstance(name, str):
        raise r.fail("name", "expected a string")
    if not isinstance(data.get("description", ""), str):
        raise r.fail("description", "expected a string")
    return Scenario(
        path=path, name=name, model=model, base=base, end_effector=ee, base_mass=base_mass,
        base_inertia=base_inertia, base_mass_scale=scale, start_joints=start_joints,
        start_attitude=start_att if start_att is not None else np.zeros(n_att),
        goal_end_effector=goal_ee, goal_end_effector_attitude=goal_ee_att,
        goal_joints=goal_joints, goal_attitude=goal_att, tol_end_effector_m=tol_ee,
        tol_attitude_deg=tol_att, obstacles=obstacles, planner=planner, torque_limits=torque,
        duration_s=duration, sample_dt_s=sample_dt, raw=data,
    )


def _planner(r: FieldReader, t: dict[str, Any]) -> PlannerSettings:
    d = PlannerSettings()
    algo = t.get("algorithm", d.algorithm)
    if algo not in PLANNERS:
        raise r.fail("[planner] algorithm",
                     f"unknown planner {algo!r}; valid: {', '.join(PLANNERS)}")
    coll = t.get("collision", d.collision)
    if coll not in COLLISION_METHODS:
        raise r.fail("[planner] collision",
                     f"unknown method {coll!r}; valid: {', '.join(COLLISION_METHODS)}")
    k_rk = r.number(t, "planner", "k_rk", d.k_rk, positive=True, integer=True)
    if k_rk % 2:
        raise r.fail("[planner] k_rk", f"must be even (half bang-bang, half damping), got {k_rk}")
    _at_most(r, "k_rk", MAX_K_RK, k_rk)
    g = r.number(t, "planner", "g_rrt", d.g_rrt)
    if g >= 0:
        raise r.fail("[planner] g_rrt", f"must be < 0 (a damping gain), got {g}")
    zeta = r.vector(t, "planner", "zeta", 4)
    if zeta is not None and (np.any(zeta < 0) or not np.any(zeta[2:] > 0)):
        raise r.fail("[planner] zeta", "weights must be ≥ 0 with ζ3 or ζ4 > 0")
    for key in ("self_collision", "exact_arrival"):
        if key in t and not isinstance(t[key], bool):
            raise r.fail(f"[planner] {key}", f"expected true or false, got {t[key]!r}")
    k_bi = r.number(t, "planner", "k_bi", d.k_bi, integer=True)
    if k_bi < 0:
        raise r.fail("[planner] k_bi", f"must be ≥ 0, got {k_bi}")
    seed = r.number(t, "planner", "seed", d.seed, integer=True)
    if seed < 0:
        raise r.fail("[planner] seed", f"must be ≥ 0, got {seed}")
    window = r.number(t, "planner", "smoothing_window", d.smoothing_window, positive=True,
                      integer=True)
    subset = r.number(t, "planner", "control_subset", d.control_subset, integer=True)
    if subset < 0:
        raise r.fail("[planner] control_subset", f"must be ≥ 0, got {subset}")
    rrt_n = t.get("rrt_n_vertices")
    return PlannerSettings(
        algorithm=algo,
        n_vertices=_at_least(r, "n_vertices", 2, r.number(t, "planner", "n_vertices",
                                                          d.n_vertices, integer=True)),
        k_rk=k_rk,
        t_rk=r.number(t, "planner", "t_rk", d.t_rk, positive=True),
        k_bi=k_bi,
        u_rrt=r.number(t, "planner", "u_rrt", d.u_rrt, positive=True),
        g_rrt=g,
        h_rrt=r.number(t, "planner", "h_rrt", d.h_rrt, positive=True, integer=True),
        zeta=tuple(float(z) for z in zeta) if zeta is not None else d.zeta,  # type: ignore[arg-type]
        seed=seed,
        collision=coll,
        batch_size=r.number(t, "planner", "batch_size", d.batch_size, positive=True, integer=True),
        smoothing_window=window,
        attitude_range_deg=_at_most(r, "attitude_range_deg", 180.0, r.number(
            t, "planner", "attitude_range_deg", d.attitude_range_deg, positive=True)),
        joint_rate_range=r.number(t, "planner", "joint_rate_range", d.joint_rate_range,
                                  positive=True),
        self_collision=t.get("self_collision"),
        control_subset=subset,
        exact_arrival=bool(t.get("exact_arrival", d.exact_arrival)),
        clearance=_clearance(r, t, d.clearance),
        rrt_n_vertices=None if rrt_n is None else _at_least(r, "rrt_n_vertices", 2, r.number(
            t, "planner", "rrt_n_vertices", None, integer=True)),
    )


def _clearance(r: FieldReader, t: dict[str, Any], default: float) -> float:
    value: float = r.number(t, "planner", "clearance", default)
    if value < 0:
        raise r.fail("[planner] clearance", f"must be ≥ 0 (m), got {value!r}")
    return value


def _at_least(r: FieldReader, key: str, bound: int, value: int) -> int:
    if value < bound:
        raise r.fail(f"[planner] {key}", f"must be ≥ {bound} (a tree of one vertex is only its "
                     f"root), got {value!r}")
    return value


def _at_most(r: FieldReader, key: str, bound: float, value: float) -> float:
    if value > bound:
        raise r.fail(f"[planner] {key}", f"must be ≤ {bound:g}, got {value!r}")
    return value
