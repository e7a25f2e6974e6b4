"""The ``[planner]`` table as the options the modules take, and the one table of its keys.

:class:`PlannerSettings` nests the modules' own frozen options: the trees'
(:class:`~ffplan.planning.birrt.BiRRTOptions`), the system's
(:class:`~ffplan.dynamics.system.SystemOptions`) and the collision checker's
(:class:`~ffplan.collision.CollisionOptions`). Their dataclass defaults are the only defaults.
:data:`PLANNER_KEYS` says, once, which scenario key sets which field, in which unit and how it
is validated; the scenario reader, the writer of the resolved scenario, campaign grids and the
CLI overrides all read it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields, is_dataclass, replace
from typing import Any

from ffplan.collision import CollisionOptions
from ffplan.dynamics.system import SystemOptions
from ffplan.planning.birrt import BiRRTOptions

#: RK4 steps per extension beyond which a plan is refused (the paper uses 10)
MAX_K_RK = 10_000


def planner_names() -> tuple[str, ...]:
    """The planners a scenario may name (the planner registry's names)."""
    from ffplan.planning.registry import names

    return tuple(names())


@dataclass(frozen=True)
class PlannerSettings:
    """The ``[planner]`` table, typed.

    Attributes:
        algorithm: the planner (a name of the planner registry).
        tree: tree growth (Algorithm 1): vertices, k_bi, rounds, seed.
        system: extension and metric (Algorithm 2, eq. 21): RK4, bang-bang, damping, sampling.
        collision: how collisions are checked, and the clearance kept while growing the trees.
        smoothing_window: samples of the moving average of the connected path.
        exact_arrival: correct the connected path so that it arrives exactly.
        rrt_n_vertices: vertices of the one-directional RRT (default: ``tree.n_vertices``).
    """

    algorithm: str = "birrt"
    tree: BiRRTOptions = field(default_factory=BiRRTOptions)
    system: SystemOptions = field(default_factory=SystemOptions)
    collision: CollisionOptions = field(default_factory=CollisionOptions)
    smoothing_window: int = 25
    exact_arrival: bool = True
    rrt_n_vertices: int | None = None

    @property
    def seed(self) -> int:
        """The seed of every random draw of the plan."""
        return self.tree.seed

    @property
    def n_vertices(self) -> int:
        """Vertices per tree."""
        return self.tree.n_vertices

    def value(self, key: str) -> Any:
        """The value of scenario key ``key`` (in the scenario's unit)."""
        spec = PLANNER_KEYS[key]
        return _get(self, spec.path)

    def with_values(self, **values: Any) -> PlannerSettings:
        """A copy with scenario keys replaced (``None`` values are ignored)."""
        out = self
        for key, value in values.items():
            if value is None:
                continue
            if key not in PLANNER_KEYS:
                raise KeyError(f"unknown [planner] key {key!r}; valid: "
                               f"{', '.join(sorted(PLANNER_KEYS))}")
            spec = PLANNER_KEYS[key]
            out = _set(out, spec.path, spec.from_scenario(value))
        return out

    def scenario_table(self) -> dict[str, Any]:
        """Every key of the table as resolved (``None`` values left out), TOML-ready."""
        table: dict[str, Any] = {}
        for key in PLANNER_KEYS:
            value = self.value(key)
            if value is not None:
                table[key] = list(value) if isinstance(value, tuple) else value
        return table


@dataclass(frozen=True)
class PlannerKey:
    """One scenario key of ``[planner]``: where it goes, its unit and its checks.

    Attributes:
        path: the field it sets, dotted (``system.t_rk_s``).
        kind: ``int``, ``float``, ``bool``, ``str`` or ``"weights"`` (four numbers).
        unit: the scenario's unit, for messages and docs.
        positive: must be > 0.
        minimum / maximum: bounds (inclusive).
        choices: gives the valid values (known only at run time: the registry's planners).
        check: one more rule: returns a message when the value breaks it.
        why: the reason for the bounds, said with a value outside them.
    """

    path: str
    kind: Any
    unit: str = ""
    positive: bool = False
    minimum: float | None = None
    maximum: float | None = None
    choices: Callable[[], tuple[str, ...]] | None = None
    check: Callable[[Any], str | None] | None = None
    why: str = ""

    def from_scenario(self, value: Any) -> Any:
        """Field value of a scenario value (lists become tuples: the options are frozen)."""
        return tuple(float(x) for x in value) if isinstance(value, list) else value


def _zeta(value: tuple[float, ...]) -> str | None:
    ok = all(z >= 0 for z in value) and any(z > 0 for z in value[2:])
    return None if ok else "weights must be ≥ 0 with ζ3 or ζ4 > 0"


def _negative(value: float) -> str | None:
    return None if value < 0 else f"must be < 0 (a damping gain), got {value}"


_ONE_VERTEX = "a tree of one vertex is only its root"

#: every ``[planner]`` key: the field it sets, its unit and its checks
PLANNER_KEYS: dict[str, PlannerKey] = {
    "algorithm": PlannerKey("algorithm", str, choices=planner_names),
    "n_vertices": PlannerKey("tree.n_vertices", int, minimum=2, why=_ONE_VERTEX),
    "k_bi": PlannerKey("tree.k_bi", int, minimum=0),
    "batch_size": PlannerKey("tree.batch_size", int, positive=True),
    "seed": PlannerKey("tree.seed", int, minimum=0),
    "max_iterations_factor": PlannerKey("tree.max_iterations_factor", int, positive=True),
    "k_rk": PlannerKey("system.k_rk", int, positive=True, maximum=MAX_K_RK),
    "t_rk": PlannerKey("system.t_rk_s", float, "s", positive=True),
    "u_rrt": PlannerKey("system.u_rrt_nm", float, "N·m", positive=True),
    "g_rrt": PlannerKey("system.g_rrt", float, "N·m·s/rad", check=_negative),
    "zeta": PlannerKey("system.zeta", "weights", check=_zeta),
    "attitude_range_deg": PlannerKey("system.attitude_range_deg", float, "deg", positive=True,
                                     maximum=180.0),
    "joint_rate_range": PlannerKey("system.joint_rate_range", float, "rad/s", positive=True),
    "omega_range": PlannerKey("system.omega_range", float, "rad/s", positive=True),
    "control_subset": PlannerKey("system.control_subset", int, minimum=0),
    "collision": PlannerKey("collision.method", str),
    "h_rrt": PlannerKey("collision.h_rrt", int, positive=True),
    "self_collision": PlannerKey("collision.self_collision", bool),
    "clearance": PlannerKey("collision.margin_m", float, "m", minimum=0.0),
    "smoothing_window": PlannerKey("smoothing_window", int, positive=True),
    "exact_arrival": PlannerKey("exact_arrival", bool),
    "rrt_n_vertices": PlannerKey("rrt_n_vertices", int, minimum=2, why=_ONE_VERTEX),
}

#: fields of the nested options that are not scenario keys (set by the code, not the user)
INTERNAL_FIELDS = ("collision.base_vs_obstacles", "collision.convex_hulls")


def _get(obj: Any, path: str) -> Any:
    for name in path.split("."):
        obj = getattr(obj, name)
    return obj


def _set(obj: Any, path: str, value: Any) -> Any:
    head, _, rest = path.partition(".")
    if not rest:
        return replace(obj, **{head: value})
    return replace(obj, **{head: _set(getattr(obj, head), rest, value)})


def field_paths(cls: type = PlannerSettings, prefix: str = "") -> list[str]:
    """Dotted paths of every leaf field of the (nested) options."""
    out: list[str] = []
    for f in fields(cls):
        default = f.default_factory() if callable(f.default_factory) else f.default
        if is_dataclass(default):
            out += field_paths(type(default), f"{prefix}{f.name}.")
        else:
            out.append(prefix + f.name)
    return out
