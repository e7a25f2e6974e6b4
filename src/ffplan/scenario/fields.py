"""Reading the fields of a scenario file: each check names the file, the section and the key.

The primitives of :mod:`ffplan.scenario` (numbers, vectors, the TOML file itself) and the parts
of a scenario whose checks need more than a type: the robot model (its URDF, its base kind,
the base inertia) and the obstacles (a mesh must be one coal parses).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from ffplan._types import FloatArray
from ffplan.bases import BaseKind, base_kind
from ffplan.bounds import Bound
from ffplan.collision.obstacles import PLANAR_PRISM_HEIGHT, SHAPES, Obstacle, load_mesh
from ffplan.errors import ModelError, ScenarioError
from ffplan.robot.bundled import BUNDLED_MODELS
from ffplan.robot.urdf_check import MAX_MASS_KG, MAX_MOMENT_KGM2
from ffplan.trajectory.timing import TIMINGS

#: the longest motion (s): ``verify`` simulates the torques at 1 ms steps
MAX_DURATION_S = 600.0
#: the widest spacing of trajectory.csv rows in the planner's own timing (s)
MAX_SAMPLE_DT_S = 0.1
#: angles (rad) beyond this in size lose the precision of sin and cos
MAX_ANGLE_RAD = 1000.0
#: the most obstacles a scenario may hold (each is checked against every link of every
#: candidate: 20,000 ran past 600 s)
MAX_OBSTACLES = 1000

#: what the numeric keys outside ``[planner]`` accept (``[planner]``'s: its options' fields)
BOUNDS: dict[str, Bound] = {
    # as for a URDF's links: beyond these the dynamics lose every digit
    "[robot] base_mass": Bound(above=0.0, maximum=MAX_MASS_KG, optional=True, unit="kg"),
    "[robot] base_mass_scale": Bound(above=0.0, maximum=1e6),
    "[tolerance] end_effector": Bound(above=0.0, unit="m"),
    "[tolerance] base_attitude": Bound(above=0.0, unit="deg"),
    "[trajectory] duration": Bound(above=0.0, maximum=MAX_DURATION_S, optional=True, unit="s"),
    "[trajectory] sample_dt": Bound(above=0.0, maximum=MAX_SAMPLE_DT_S, unit="s"),
    "[trajectory] timing": Bound(str, choices=lambda: TIMINGS, noun="timing"),
    # a capture (ffplan.scenario.target): the time within what verify simulates
    "[goal] capture_time": Bound(above=0.0, maximum=MAX_DURATION_S, optional=True, unit="s"),
    "[target] mass": Bound(above=0.0, maximum=MAX_MASS_KG, optional=True, unit="kg"),
    "[tolerance] capture_position": Bound(above=0.0, unit="m"),
    "[tolerance] capture_velocity": Bound(above=0.0, unit="m/s"),
    "[tolerance] capture_angular_velocity": Bound(above=0.0, unit="deg/s"),
    "[tolerance] capture_attitude": Bound(above=0.0, unit="deg"),
}

OBSTACLE_KEYS = {"shape", "center", "size", "radius", "length", "rotation", "file", "scale",
                 "name", "clearance", "on"}
#: ``[[obstacles]] on``: the frame an obstacle is fixed in (CS_ine, or the moving target's)
OBSTACLE_FRAMES = ("inertial", "target")


class FieldReader:
    """Typed access to a parsed scenario; errors name the file and the key."""

    def __init__(self, path: Path | None, data: dict[str, Any]) -> None:
        self.path = path
        self.data = data
        self.where = str(path) if path else "<scenario>"

    def fail(self, key: str, message: str) -> ScenarioError:
        """The error of ``key`` (``[section] key``), naming the file."""
        return ScenarioError(f"{self.where}: {key}: {message}")

    def table(self, name: str) -> dict[str, Any]:
        """A section (an empty one when absent)."""
        value = self.data.get(name, {})
        if not isinstance(value, dict):
            raise self.fail(f"[{name}]", "expected a table")
        return value

    def number(self, table: dict[str, Any], sect: str, key: str, default: Any = None,
               *, positive: bool = False, bound: Bound | None = None) -> Any:
        """A finite number within ``bound`` (> 0 if ``positive``).

        ``default`` when absent; ``...`` makes it required.
        """
        if key not in table:
            if default is ...:
                raise self.fail(f"[{sect}] {key}", "missing (required)")
            return default
        try:
            return (bound or Bound(above=0.0 if positive else None)).accept(table[key])
        except ValueError as err:
            raise self.fail(f"[{sect}] {key}", str(err)) from err

    def vector(self, table: dict[str, Any], sect: str, key: str, length: int | None = None,
               *, required: bool = False, angles: bool = False) -> FloatArray | None:
        """A list of finite numbers (a scalar for length 1), of ``length`` if given.

        ``angles``: each within ±:data:`MAX_ANGLE_RAD`.
        """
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
        if length is not None and len(v) != length:
            raise self.fail(f"[{sect}] {key}", f"expected {length} values, got {len(v)}")
        arr = finite_array(v)
        if arr is None:
            raise self.fail(f"[{sect}] {key}", "values must be finite")
        if angles and np.any(np.abs(arr) > MAX_ANGLE_RAD):
            raise self.fail(f"[{sect}] {key}", f"angles must be within ±{MAX_ANGLE_RAD:g} rad "
                            f"(larger ones lose the precision of sin and cos), got {v!r}")
        return arr


def finite_array(values: list[Any]) -> FloatArray | None:
    """The numbers as floats, None if one is not finite (or too large for a float)."""
    try:
        arr = np.asarray(values, dtype=float)
    except OverflowError:  # an integer of hundreds of digits
        return None
    return arr if np.all(np.isfinite(arr)) else None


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
        raise ScenarioError(f"{kind} file {short(str(p))}: {err.strerror or err}") from err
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
    except RecursionError as err:  # the parser recurses once per level of nesting
        raise ScenarioError(f"{p}: malformed TOML: arrays or inline tables nested too deep "
                            "(hundreds of levels)") from err


def short(text: str, n: int = 80) -> str:
    """``text`` cut to ``n`` characters (a path too long to print)."""
    return text if len(text) <= n else f"{text[:n]}..."


def read_obstacles(r: FieldReader, items: Any, kind: BaseKind, base_dir: Path
                   ) -> list[Obstacle]:
    """``[[obstacles]]``: shapes, sizes, poses; a mesh must be one coal parses.

    In a planar scenario (a base that turns about z only) obstacles are shapes of the plane:
    centres and sizes have 2 values, a rotation is one yaw, and they are prisms across it.
    """
    if not isinstance(items, list):
        raise r.fail("[[obstacles]]", "expected an array of tables")
    if len(items) > MAX_OBSTACLES:
        raise r.fail("[[obstacles]]", f"at most {MAX_OBSTACLES} obstacles, got {len(items)} "
                     "(each is checked against every link at every candidate)")
    planar = kind.io.in_plane
    return [_obstacle(r, k, item, planar, base_dir) for k, item in enumerate(items)]


_SHAPE_KEYS = {"box": ("size",), "sphere": ("radius",), "cylinder": ("radius", "length"),
               "capsule": ("radius", "length"), "mesh": ("file", "scale")}


def _obstacle(r: FieldReader, k: int, item: Any, planar: bool, base_dir: Path) -> Obstacle:
    sect = f"obstacles #{k + 1}"
    if not isinstance(item, dict):
        raise r.fail(f"[[{sect}]]", "expected a table")
    for key in item:
        if key not in OBSTACLE_KEYS:
            raise r.fail(f"[{sect}] {key}",
                         f"unknown key; valid: {', '.join(sorted(OBSTACLE_KEYS))}")
    shape = item.get("shape", "box")
    if shape not in SHAPES:
        raise r.fail(f"[{sect}] shape", f"unknown shape {shape!r}; valid: {', '.join(SHAPES)}")
    for key in ("size", "radius", "length", "file", "scale"):
        if key in item and key not in _SHAPE_KEYS[shape]:
            raise r.fail(f"[{sect}] {key}", f"not a key of a {shape} (its keys: "
                         f"{', '.join(_SHAPE_KEYS[shape])}, center, rotation, name, "
                         "clearance, on)")
    dim = 2 if planar else 3
    center = r.vector(item, sect, "center", dim, required=True)
    assert center is not None
    rot = r.vector(item, sect, "rotation", 1 if planar else 3, angles=True)
    rot_zyx = np.zeros(3) if rot is None else (
        np.array([rot[0], 0.0, 0.0]) if planar else rot)
    if planar and shape == "capsule":
        # a capsule lies in the plane: its axis along the obstacle's x (yaw = rotation)
        rot_zyx = np.array([rot_zyx[0], np.pi / 2, 0.0])
    name = item.get("name", f"obstacle_{k + 1}")
    if not isinstance(name, str):
        raise r.fail(f"[{sect}] name", f"expected a string, got {name!r}")
    clearance = r.number(item, sect, "clearance")
    if clearance is not None and clearance < 0:
        raise r.fail(f"[{sect}] clearance", f"must be ≥ 0 (m), got {clearance}")
    on = item.get("on", "inertial")
    if on not in OBSTACLE_FRAMES:
        raise r.fail(f"[{sect}] on", f"expected one of {', '.join(map(repr, OBSTACLE_FRAMES))}"
                     f", got {on!r}")
    return Obstacle(shape=shape, center=np.append(center, 0.0) if planar else center,
                    rotation_zyx=rot_zyx, name=str(name), clearance_m=clearance,
                    on_target=on == "target",
                    prism_height_m=PLANAR_PRISM_HEIGHT if planar else None,
                    **_dimensions(r, sect, item, shape, planar, base_dir))


def _dimensions(r: FieldReader, sect: str, item: dict[str, Any], shape: str, planar: bool,
                base_dir: Path) -> dict[str, Any]:
    """Size, radius, length or mesh file and scale of one obstacle, by its shape."""
    out: dict[str, Any] = {}
    if shape == "box":
        s = r.vector(item, sect, "size", 2 if planar else 3, required=True)
        assert s is not None
        if np.any(s <= 0):
            raise r.fail(f"[{sect}] size", "edge lengths must be > 0")
        out["size"] = np.append(s, PLANAR_PRISM_HEIGHT) if planar else s
    if shape in ("sphere", "cylinder", "capsule"):
        out["radius"] = r.number(item, sect, "radius", ..., positive=True)
    if shape in ("cylinder", "capsule"):
        default_len = PLANAR_PRISM_HEIGHT if planar and shape == "cylinder" else ...
        out["length"] = r.number(item, sect, "length", default_len, positive=True)
    if shape == "mesh":
        f = item.get("file")
        if not isinstance(f, str) or not f:
            raise r.fail(f"[{sect}] file", "expected the path of an STL/OBJ/DAE mesh")
        scale = r.vector(item, sect, "scale", 3)
        if scale is not None and np.any(scale <= 0):
            raise r.fail(f"[{sect}] scale", f"factors must be > 0, got {scale.tolist()}")
        try:
            out["file"] = (base_dir / f).resolve()
            load_mesh(out["file"], scale)
        except (OSError, ValueError) as err:
            raise r.fail(f"[{sect}] file", str(err)) from err
        out["scale"] = scale
    return out


def read_urdf_path(r: FieldReader, base_dir: Path, text: str) -> str:
    """``[robot] urdf``: an existing file (absolute path)."""
    try:
        path = (base_dir / text).resolve()
        if path.is_dir():
            raise r.fail("[robot] urdf", f"{path} is a directory, not a URDF file")
        if not path.is_file():
            raise r.fail("[robot] urdf", f"URDF file not found: {path}")
    except OSError as err:  # a name longer than the file system allows, ...
        raise r.fail("[robot] urdf", f"{short(text)}: {err.strerror or err}") from err
    return str(path)


def read_base_kind(r: FieldReader, model: str, base: str | None) -> BaseKind:
    """``[robot] base``, the bundled model's, or what the URDF's joints call for."""
    if base is not None:
        return base_kind(base)
    if model in BUNDLED_MODELS:
        return BUNDLED_MODELS[model].kind
    from ffplan.robot.chaser import detect_base

    try:
        return detect_base(Path(model))
    except ModelError as err:
        raise r.fail("[robot] urdf", str(err)) from err


def read_base_inertia(r: FieldReader, value: Any, kind: BaseKind
                      ) -> float | list[float] | None:
    """``[robot] base_inertia``: planar a scalar about z; 3 moments or a 3×3 matrix."""
    if value is None:
        return None
    planar = kind.turn_axis is not None  # a scalar: the moment about the one axis it turns about
    shapes = "a number (planar, about z), 3 numbers or a 3×3 list" if planar else \
        "3 numbers [Ixx, Iyy, Izz] or a 3×3 list (a 3D base)"
    read_moments(r, "[robot] base_inertia", value, shapes, scalar_about_z=planar)
    return float(value) if _is_number(value) else value


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def read_moments(r: FieldReader, key: str, value: Any,
                 shapes: str = "3 numbers [Ixx, Iyy, Izz] or a 3×3 list", *,
                 scalar_about_z: bool = False) -> FloatArray:
    """An inertia (kg·m²): 3 principal moments or a symmetric, positive definite 3×3 list.

    ``scalar_about_z``: a number is the moment about z (the other axes' are then 1).
    """
    rows = value if isinstance(value, list) else [value]
    flat = [x for row in rows for x in (row if isinstance(row, list) else [row])]
    if not flat or not all(_is_number(x) for x in flat):
        raise r.fail(key, f"expected {shapes} (kg·m²), got {value!r}")
    arr = finite_array(flat)
    if arr is None:
        raise r.fail(key, "values must be finite")
    if _is_number(value) and scalar_about_z:
        matrix = np.diag([1.0, 1.0, float(value)])
    elif isinstance(value, list) and len(value) == 3 and all(_is_number(x) for x in value):
        matrix = np.diag(arr)
    elif isinstance(value, list) and len(value) == 3 and all(
            isinstance(row, list) and len(row) == 3 for row in value):
        matrix = arr.reshape(3, 3)
        if not np.allclose(matrix, matrix.T, rtol=1e-9, atol=1e-12):
            raise r.fail(key, "a 3×3 inertia must be symmetric")
    else:
        raise r.fail(key, f"expected {shapes} (kg·m²), got {value!r}")
    moments = np.linalg.eigvalsh(matrix)
    if np.any(moments <= 0.0):
        raise r.fail(key, f"must be positive definite (moments > 0), got {value!r}")
    if np.any(moments > MAX_MOMENT_KGM2):
        raise r.fail(key, f"principal moments must be ≤ {MAX_MOMENT_KGM2:g} kg·m²")
    return np.asarray(matrix, dtype=float)
