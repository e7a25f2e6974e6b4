"""Scenario files (TOML) → a typed, validated :class:`Scenario` (the contract in DESIGN.md).

Every problem is reported as a :class:`ScenarioError` naming the file and the key, and what is
valid. Paths inside the file are relative to the file.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ffplan._types import FloatArray
from ffplan.collision.obstacles import PLANAR_PRISM_HEIGHT, SHAPES, Obstacle, load_mesh
from ffplan.errors import ModelError, ScenarioError
from ffplan.robot.bundled import BUNDLED_MODELS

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
_OBSTACLE_KEYS = {"shape", "center", "size", "radius", "length", "rotation", "file", "scale",
                  "name"}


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


class _Reader:
    def __init__(self, path: Path | None, data: dict[str, Any]) -> None:
        self.path = path
        self.data = data
        self.where = str(path) if path else "<scenario>"

    def fail(self, key: str, message: str) -> ScenarioError:
        return ScenarioError(f"{self.where}: {key}: {message}")

    def table(self, name: str) -> dict[str, Any]:
        value = self.data.get(name, {})
        if not isinstance(value, dict):
            raise self.fail(f"[{name}]", "expected a table")
        return value

    def number(self, table: dict[str, Any], sect: str, key: str, default: Any = None,
               *, positive: bool = False, integer: bool = False) -> Any:
        if key not in table:
            if default is ...:
                raise self.fail(f"[{sect}] {key}", "missing (required)")
            return default
        v = table[key]
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(f"[{sect}] {key}", f"expected a number, got {v!r}")
        if integer and (not float(v).is_integer()):
            raise self.fail(f"[{sect}] {key}", f"expected an integer, got {v!r}")
        if not math.isfinite(float(v)):
            raise self.fail(f"[{sect}] {key}", f"expected a finite number, got {v!r}")
        if positive and v <= 0:
            raise self.fail(f"[{sect}] {key}", f"must be > 0, got {v!r}")
        return int(v) if integer else float(v)

    def vector(self, table: dict[str, Any], sect: str, key: str, length: int | None = None,
               *, required: bool = False) -> FloatArray | None:
        if key not in table:
            if required:
                raise self.fail(f"[{sect}] {key}", "missing (required)")
            return None
        v = table[key]
        if isinstance(v, int | float) and not isinstance(v, bool) and length in (None, 1):
            v = [v]
        if not isinstance(v, list) or not all(
            isinstance(x, int | float) and not isinstance(x, bool) for x in v
        ):
            raise self.fail(f"[{sect}] {key}", f"expected a list of numbers, got {v!r}")
        arr = np.asarray(v, dtype=float)
        if length is not None and arr.shape != (length,):
            raise self.fail(f"[{sect}] {key}", f"expected {length} values, got {len(v)}")
        if not np.all(np.isfinite(arr)):
            raise self.fail(f"[{sect}] {key}", "values must be finite")
        return arr


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises:
        ScenarioError: missing or malformed file, unknown keys, wrong types or lengths.
    """
    p = Path(path)
    return parse_scenario(read_toml(p, "scenario"), p)


def read_toml(p: Path, kind: str) -> dict[str, Any]:
    """The table of a TOML file; a missing, malformed or binary file is a ScenarioError.

    A UTF-8 byte-order mark is accepted (editors on Windows write one).
    """
    try:
        if p.is_dir():
            raise ScenarioError(f"{kind} file {p} is a directory, not a file")
        if not p.is_file():
            raise ScenarioError(f"{kind} file not found: {p}")
        data = p.read_bytes()
    except OSError as err:  # unreadable, a name too long for the file system, ...
        raise ScenarioError(f"{kind} file {_short(str(p))}: {err.strerror or err}") from err
    if b"\0" in data:
        raise ScenarioError(f"{p}: a binary file, not a TOML {kind} file")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ScenarioError(f"{p}: not UTF-8 text (byte {err.start}); TOML files are UTF-8, "
                            "save it as UTF-8") from err
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{p}: malformed TOML: {err}") from err


def _short(text: str, n: int = 80) -> str:
    return text if len(text) <= n else f"{text[:n]}..."


def parse_scenario(data: dict[str, Any], path: Path | None = None) -> Scenario:
    """Validate a scenario given as a dict (the parsed TOML)."""
    r = _Reader(path, data)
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
        model = _urdf_path(r, base_dir, robot["urdf"])
    elif "model" in robot:
        model = robot["model"]
        if model not in BUNDLED_MODELS:
            raise r.fail("[robot] model", f"unknown model {model!r}; bundled models are: "
                         f"{', '.join(sorted(BUNDLED_MODELS))} (or give urdf = ...)")
    else:
        raise r.fail("[robot]", "missing model (a bundled name) or urdf (a path)")
    base = robot.get("base")
    if base is not None and base not in ("planar", "free-flyer"):
        raise r.fail("[robot] base", f"expected 'planar' or 'free-flyer', got {base!r}")
    ee = robot.get("end_effector")
    if ee is not None and not isinstance(ee, str):
        raise r.fail("[robot] end_effector", "expected a frame name")
    base_mass = r.number(robot, "robot", "base_mass", None, positive=True)
    scale = r.number(robot, "robot", "base_mass_scale", 1.0, positive=True)
    planar = _base_kind(r, model, base) == "planar"
    base_inertia = _base_inertia(r, robot.get("base_inertia"), planar)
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

    obstacles = _obstacles(r, data.get("obstacles", []), planar, base_dir)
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


def _obstacles(r: _Reader, items: Any, planar: bool, base_dir: Path) -> list[Obstacle]:
    if not isinstance(items, list):
        raise r.fail("[[obstacles]]", "expected an array of tables")
    out = []
    dim = 2 if planar else 3
    for k, item in enumerate(items):
        sect = f"obstacles #{k + 1}"
        if not isinstance(item, dict):
            raise r.fail(f"[[{sect}]]", "expected a table")
        for key in item:
            if key not in _OBSTACLE_KEYS:
                raise r.fail(f"[{sect}] {key}",
                             f"unknown key; valid: {', '.join(sorted(_OBSTACLE_KEYS))}")
        shape = item.get("shape", "box")
        if shape not in SHAPES:
            raise r.fail(f"[{sect}] shape", f"unknown shape {shape!r}; valid: {', '.join(SHAPES)}")
        center = r.vector(item, sect, "center", dim, required=True)
        assert center is not None
        rot = r.vector(item, sect, "rotation", 1 if planar else 3)
        rot_zyx = np.zeros(3) if rot is None else (
            np.array([rot[0], 0.0, 0.0]) if planar else rot)
        c3 = np.append(center, 0.0) if planar else center
        size = radius = length = None
        file = None
        scale = None
        if shape == "box":
            s = r.vector(item, sect, "size", dim, required=True)
            assert s is not None
            if np.any(s <= 0):
                raise r.fail(f"[{sect}] size", "edge lengths must be > 0")
            size = np.append(s, PLANAR_PRISM_HEIGHT) if planar else s
        if shape in ("sphere", "cylinder", "capsule"):
            radius = r.number(item, sect, "radius", ..., positive=True)
        if shape in ("cylinder", "capsule"):
            default_len = PLANAR_PRISM_HEIGHT if planar and shape == "cylinder" else ...
            length = r.number(item, sect, "length", default_len, positive=True)
            if planar and shape == "capsule":
                # a capsule lies in the plane: its axis along the obstacle's x (yaw = rotation)
                rot_zyx = np.array([rot_zyx[0], np.pi / 2, 0.0])
        if shape == "mesh":
            f = item.get("file")
            if not isinstance(f, str) or not f:
                raise r.fail(f"[{sect}] file", "expected the path of an STL/OBJ/DAE mesh")
            scale = r.vector(item, sect, "scale", 3)
            if scale is not None and np.any(scale <= 0):
                raise r.fail(f"[{sect}] scale", f"factors must be > 0, got {scale.tolist()}")
            try:
                file = (base_dir / f).resolve()
                load_mesh(file, scale)
            except (OSError, ValueError) as err:
                raise r.fail(f"[{sect}] file", str(err)) from err
        for key in ("size", "radius", "length", "file", "scale"):
            used = {"box": ("size",), "sphere": ("radius",), "cylinder": ("radius", "length"),
                    "capsule": ("radius", "length"), "mesh": ("file", "scale")}[shape]
            if key in item and key not in used:
                raise r.fail(f"[{sect}] {key}", f"not a key of a {shape} (its keys: "
                             f"{', '.join(used)}, center, rotation, name)")
        name = item.get("name", f"obstacle_{k + 1}")
        if not isinstance(name, str):
            raise r.fail(f"[{sect}] name", f"expected a string, got {name!r}")
        out.append(Obstacle(shape=shape, center=c3, rotation_zyx=rot_zyx, size=size,
                            radius=radius, length=length, file=file, scale=scale, planar=planar,
                            name=str(name)))
    return out


def _planner(r: _Reader, t: dict[str, Any]) -> PlannerSettings:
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


def _urdf_path(r: _Reader, base_dir: Path, text: str) -> str:
    try:
        path = (base_dir / text).resolve()
        if path.is_dir():
            raise r.fail("[robot] urdf", f"{path} is a directory, not a URDF file")
        if not path.is_file():
            raise r.fail("[robot] urdf", f"URDF file not found: {path}")
    except OSError as err:  # a name longer than the file system allows, ...
        raise r.fail("[robot] urdf", f"{_short(text)}: {err.strerror or err}") from err
    return str(path)


def _base_kind(r: _Reader, model: str, base: str | None) -> str:
    """``[robot] base``, the bundled model's, or what the URDF's joints call for."""
    if base is not None:
        return base
    if model in BUNDLED_MODELS:
        return BUNDLED_MODELS[model].base
    from ffplan.robot.chaser import detect_base

    try:
        return detect_base(Path(model))
    except ModelError as err:
        raise r.fail("[robot] urdf", str(err)) from err


def _base_inertia(r: _Reader, value: Any, planar: bool) -> float | list[float] | None:
    """``[robot] base_inertia``: planar a scalar about z; 3 moments or a 3×3 matrix."""
    if value is None:
        return None
    key = "[robot] base_inertia"
    shapes = "a number (planar, about z), 3 numbers or a 3×3 list" if planar else \
        "3 numbers [Ixx, Iyy, Izz] or a 3×3 list (a 3D base)"

    def number(x: Any) -> bool:
        return isinstance(x, int | float) and not isinstance(x, bool)

    rows = value if isinstance(value, list) else [value]
    flat = [x for row in rows for x in (row if isinstance(row, list) else [row])]
    if not flat or not all(number(x) for x in flat):
        raise r.fail(key, f"expected {shapes} (kg·m²), got {value!r}")
    if not all(math.isfinite(float(x)) for x in flat):
        raise r.fail(key, "values must be finite")
    arr = np.asarray(flat, dtype=float)
    if number(value) and planar:
        matrix = np.diag([1.0, 1.0, float(value)])
    elif isinstance(value, list) and len(value) == 3 and all(number(x) for x in value):
        matrix = np.diag(arr)
    elif isinstance(value, list) and len(value) == 3 and all(
            isinstance(row, list) and len(row) == 3 for row in value):
        matrix = arr.reshape(3, 3)
        if not np.allclose(matrix, matrix.T, rtol=1e-9, atol=1e-12):
            raise r.fail(key, "a 3×3 inertia must be symmetric")
    else:
        raise r.fail(key, f"expected {shapes} (kg·m²), got {value!r}")
    if np.any(np.linalg.eigvalsh(matrix) <= 0.0):
        raise r.fail(key, f"must be positive definite (moments > 0), got {value!r}")
    return float(value) if number(value) else value


def _clearance(r: _Reader, t: dict[str, Any], default: float) -> float:
    value: float = r.number(t, "planner", "clearance", default)
    if value < 0:
        raise r.fail("[planner] clearance", f"must be ≥ 0 (m), got {value!r}")
    return value


def _at_least(r: _Reader, key: str, bound: int, value: int) -> int:
    if value < bound:
        raise r.fail(f"[planner] {key}", f"must be ≥ {bound} (a tree of one vertex is only its "
                     f"root), got {value!r}")
    return value


def _at_most(r: _Reader, key: str, bound: float, value: float) -> float:
    if value > bound:
        raise r.fail(f"[planner] {key}", f"must be ≤ {bound:g}, got {value!r}")
    return value
