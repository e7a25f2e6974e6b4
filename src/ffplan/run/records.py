"""The blocks of summary.json as typed records: one frozen dataclass per block, to and from JSON.

A record's fields are its block's keys, in the order summary.json writes them (a field's
``key`` metadata names a key that is not a Python name: ``clearance.self``). A field without a
default is written always (``null`` when its type allows None and it is None) and must be
present when a block is read; a field whose default is None is written only when it is not
None. Keys a record does not know are kept in ``more`` (written after the known ones), so that a
summary read and rewritten loses nothing. The keys, units and meaning are documented in
docs/run-directory.md.

``steering`` and ``exact_arrival`` are ``{"enabled": false}`` when the stage did not run: the
summary holds None for them, and a record (:class:`SteeringReport`, :class:`ArrivalReport`)
when it ran, written with ``"enabled": true`` first (:func:`stage_to_json`).
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Self, TypeAlias, TypeVar, Union

from ffplan.errors import OutputError

#: a JSON value as :mod:`json` reads it (objects and arrays of JSON values)
JSONValue: TypeAlias = (None | bool | int | float | str | Sequence["JSONValue"]
                        | Mapping[str, "JSONValue"])
#: a JSON object
JSONObject: TypeAlias = Mapping[str, JSONValue]

R = TypeVar("R", bound="Record")


@dataclass(frozen=True, kw_only=True)
class Record:
    """A summary.json block (see the module docstring); subclasses declare its keys.

    Attributes:
        more: keys of the block this version does not know (kept when a summary is rewritten).
    """

    more: JSONObject = field(default_factory=dict)

    def to_json(self) -> dict[str, JSONValue]:
        """The block's object (keys in the order of the fields, then ``more``)."""
        out: dict[str, JSONValue] = {}
        for f in _fields(type(self)):
            value = getattr(self, f.name)
            if value is not None or f.default is dataclasses.MISSING:
                out[f.metadata.get("key", f.name)] = _to_json(value)
        out.update(self.more)
        return out

    @classmethod
    def from_json(cls, data: object, where: str) -> Self:
        """Read the block; ``where`` names it in errors (``summary.json: steering``).

        Raises:
            OutputError: not an object, a key missing, or a value of the wrong type.
        """
        if not isinstance(data, Mapping):
            raise OutputError(f"{where}: expected an object, got {_kind(data)}")
        hints = _hints(cls)
        known: dict[str, Any] = {}
        keys = set()
        for f in _fields(cls):
            key = f.metadata.get("key", f.name)
            keys.add(key)
            if key in data:
                known[f.name] = _read(data[key], hints[f.name], f"{where}.{key}")
            elif f.default is dataclasses.MISSING:
                raise OutputError(f"{where}: missing key {key!r}")
        return cls(**known, more={k: v for k, v in data.items() if k not in keys})


def stage_to_json(record: Record | None) -> dict[str, JSONValue]:
    """A stage's block: ``{"enabled": false}`` (None), else ``"enabled": true`` and the record."""
    return {"enabled": False} if record is None else {"enabled": True, **record.to_json()}


def stage_from_json(cls: type[R], data: object, where: str) -> R | None:
    """A stage's record from its block (None for ``{"enabled": false}``).

    Raises:
        OutputError: not a stage block (``enabled`` missing or not a boolean, or a disabled
            stage with other keys).
    """
    if not isinstance(data, Mapping) or not isinstance(data.get("enabled"), bool):
        raise OutputError(f"{where}: expected an object with a boolean 'enabled'")
    rest = {k: v for k, v in data.items() if k != "enabled"}
    if not data["enabled"]:
        if rest:
            raise OutputError(f"{where}: a stage that did not run (enabled false) holds "
                              f"other keys: {', '.join(sorted(rest))}")
        return None
    return cls.from_json(rest, where)


@dataclass(frozen=True, kw_only=True)
class SteeringReport(Record):
    """``steering``: the optimiser's report, when it ran.

    The keys from ``largest_joint_deviation_rad`` to ``goal_joints`` are written on success,
    ``best_attitude_residual_deg`` on failure; ``seed`` is null on failure.
    """

    success: bool
    reason: str
    largest_joint_deviation_rad: float | None = None
    n_free: int | None = None
    min_clearance_m: float | None = None
    sqp_penalty: float | None = None
    constraint_samples: int | None = None
    output_samples: int | None = None
    goal_joints: tuple[float, ...] | None = None
    seed: str | None
    seeds_tried: tuple[str, ...]
    seed_times_s: tuple[float, ...]
    iterations: int
    time_s: float
    best_attitude_residual_deg: float | None = None


@dataclass(frozen=True, kw_only=True)
class ArrivalReport(Record):
    """``exact_arrival``: the correction's report, when it ran.

    ``n_bumps``, ``active_bumps`` and ``frozen_until_s`` are written when it converged.
    """

    converged: bool
    reason: str
    iterations: int
    rounds: int
    time_s: float
    uncorrected_end_effector_error_m: float
    uncorrected_base_attitude_error_deg: float
    max_correction_rad: float
    n_bumps: int | None = None
    active_bumps: int | None = None
    frozen_until_s: float | None = None


@dataclass(frozen=True, kw_only=True)
class ApfReport(Record):
    """``apf``: the potential-field baseline's descent (``apf`` runs only)."""

    escapes: int
    simulated_steps: int
    min_distance_m: float
    planner_end_effector_error_m: float


@dataclass(frozen=True, kw_only=True)
class StageTimings(Record):
    """``timings_s``: wall time of each part (s); the stages' when they ran."""

    dynamics: float
    collision: float
    nearest_neighbours: float
    tree_growth: float
    exact_arrival: float | None = None
    steering: float | None = None


@dataclass(frozen=True, kw_only=True)
class Versions(Record):
    """``versions``: ffplan's and its libraries' (``"not installed"`` for a missing one)."""

    python: str
    ffplan: str
    pin: str
    coal: str
    numpy: str
    scipy: str


#: ``[robot] base_inertia`` as given: a number, 3 moments or a 3×3 list (kg·m²)
Inertia: TypeAlias = float | tuple[float, ...] | tuple[tuple[float, ...], ...]


@dataclass(frozen=True, kw_only=True)
class ModelSource(Record):
    """``model_source``: the model model.urdf was made from and the overrides applied to it."""

    model: str
    base_mass: float | None = None
    base_inertia: Inertia | None = None
    base_mass_scale: float | None = None


@dataclass(frozen=True, kw_only=True)
class PairRecord(Record):
    """The smallest distance of one obstacle's pairs, or of the self pairs (``clearance``)."""

    name: str
    clearance_m: float
    min_distance_m: float
    pair: str
    t_s: float


@dataclass(frozen=True, kw_only=True)
class ClearanceReport(Record):
    """``clearance``: the continuous verdict (``self``: None when no self pair is checked)."""

    method: str
    proven: bool
    reason: str
    min_obstacle_distance_m: float | None
    obstacles: tuple[PairRecord, ...]
    self_pairs: PairRecord | None = field(metadata={"key": "self"})
    evaluations: int


@dataclass(frozen=True, kw_only=True)
class PathQuality(Record):
    """``path_quality``: the joint path against the straight one, and the closest approach."""

    joint_path_length_rad: float
    straight_path_length_rad: float
    length_ratio: float | None
    largest_joint_excursion_rad: float
    closest_approach_t_s: float | None
    closest_approach_pair: str | None


@dataclass(frozen=True, kw_only=True)
class ToppraReport(Record):
    """``timing.toppra``: the time-optimal solve."""

    gridpoints: int
    stretch: float
    one_sided_torque_ratio: float


@dataclass(frozen=True, kw_only=True)
class TimingReport(Record):
    """``timing``: the timing, the joint limits and the rows' largest ratios to them."""

    method: str
    torque_limits_nm: tuple[float | None, ...]
    torque_limits_from: str
    joint_velocity_limits: tuple[float | None, ...]
    joint_velocity_limits_from: str
    max_torque_ratio: float | None
    max_joint_velocity_ratio: float | None
    torque_limits_enforced: bool
    within_timing_limits: bool
    toppra: ToppraReport | None = None


@dataclass(frozen=True, kw_only=True)
class BranchRecord(Record):
    """One inverse-kinematics branch of the goal (``goal_branches.branches``)."""

    joints: tuple[float, ...]
    travel_rad: float
    clearance_m: float | None
    collision_free: bool
    keeps_clearance: bool
    seed: str


@dataclass(frozen=True, kw_only=True)
class GoalBranches(Record):
    """``goal_branches``: the end-effector goal's branches, the chosen one, the one planned to."""

    chosen: int
    planned_to: int | None
    dls_runs: int
    branches: tuple[BranchRecord, ...]


def _fields(cls: type[Record]) -> list[dataclasses.Field[Any]]:
    return [f for f in dataclasses.fields(cls) if f.name != "more"]


_HINTS: dict[type[Record], dict[str, Any]] = {}


def _hints(cls: type[Record]) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _to_json(value: object) -> JSONValue:
    if isinstance(value, Record):
        return value.to_json()
    if isinstance(value, tuple):
        return [_to_json(v) for v in value]
    return typing.cast(JSONValue, value)


_NAMES = {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
          type(None): "null"}


def _read(value: object, hint: Any, where: str) -> Any:
    """``value`` as the field type ``hint`` (tuples for arrays, records for objects).

    Numbers are kept as read (an integer stays an integer where a float is expected), so
    that a summary rewritten from its record is byte for byte the one read.
    """
    origin = typing.get_origin(hint)
    if origin in (Union, types.UnionType):
        for option in typing.get_args(hint):
            try:
                return _read(value, option, where)
            except OutputError:
                continue
        raise OutputError(f"{where}: expected {_describe(hint)}, got {_kind(value)}")
    if origin is tuple:
        if not isinstance(value, list):
            raise OutputError(f"{where}: expected {_describe(hint)}, got {_kind(value)}")
        item = typing.get_args(hint)[0]
        return tuple(_read(v, item, f"{where}[{i}]") for i, v in enumerate(value))
    if isinstance(hint, type) and issubclass(hint, Record):
        return hint.from_json(value, where)
    if not _is(value, hint):
        raise OutputError(f"{where}: expected {_describe(hint)}, got {_kind(value)}")
    return value


def _is(value: object, hint: type) -> bool:
    if isinstance(value, bool):
        return hint is bool
    if hint is float:
        return isinstance(value, int | float)
    return isinstance(value, hint)


def _describe(hint: Any) -> str:
    origin = typing.get_origin(hint)
    if origin in (Union, types.UnionType):
        return " or ".join(_describe(h) for h in typing.get_args(hint))
    if origin is tuple:
        return f"a list of ({_describe(typing.get_args(hint)[0])})"
    if isinstance(hint, type) and issubclass(hint, Record):
        return "an object"
    return _NAMES.get(hint, str(hint))


def _kind(value: object) -> str:
    if isinstance(value, Mapping):
        return "an object"
    if isinstance(value, list):
        return "a list"
    return _NAMES.get(type(value), type(value).__name__)
