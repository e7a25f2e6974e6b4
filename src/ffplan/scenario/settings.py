"""The ``[planner]`` table as the options the modules take, and the one table of its keys.

:class:`PlannerSettings` nests the modules' own frozen options: the trees'
(:class:`~ffplan.planning.birrt.BiRRTOptions`), the system's
(:class:`~ffplan.dynamics.system.SystemOptions`) and the collision checker's
(:class:`~ffplan.collision.CollisionOptions`). Their dataclass defaults are the only defaults.
:data:`PLANNER_KEYS` says, once, which scenario key sets which field; the scenario reader, the
writer of the resolved scenario, campaign grids and the CLI overrides all read it. Each field
declares what it accepts (:mod:`ffplan.bounds`) and its options check it when they are made,
so a file, a CLI override, :meth:`PlannerSettings.with_values` and options built directly
meet the same checks.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, is_dataclass, replace
from typing import Any

from ffplan.bounds import ONE_VERTEX, Bound, bounded, check_fields
from ffplan.collision import CollisionOptions
from ffplan.dynamics.system import SystemOptions
from ffplan.errors import OptionError
from ffplan.planning.birrt import BiRRTOptions
from ffplan.planning.registry import traits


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
        desired_clearance_m: a distance from the obstacles (m) the steering optimiser pushes
            towards beyond the hard clearances, where that costs little joint motion (a soft
            objective; None: off). The hard clearances and the exact goal are never traded
            for it.
    """

    algorithm: str = bounded("birrt", Bound(str, choices=planner_names, noun="planner"))
    tree: BiRRTOptions = field(default_factory=BiRRTOptions)
    system: SystemOptions = field(default_factory=SystemOptions)
    collision: CollisionOptions = field(default_factory=CollisionOptions)
    smoothing_window: int = bounded(25, Bound(int, above=0))
    exact_arrival: bool = bounded(True, Bound(bool))
    rrt_n_vertices: int | None = bounded(None, Bound(int, minimum=2, optional=True,
                                                     why=ONE_VERTEX))
    desired_clearance_m: float | None = bounded(None, Bound(above=0.0, optional=True,
                                                            unit="m"))

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def seed(self) -> int:
        """The seed of every random draw of the plan."""
        return self.tree.seed

    @property
    def n_vertices(self) -> int:
        """Vertices per tree."""
        return self.tree.n_vertices

    @property
    def tree_vertices(self) -> int:
        """Vertices the chosen planner grows at most, over all its trees (memory, time).

        As its traits say (:func:`ffplan.planning.registry.traits`): ``birrt``: two trees of
        ``n_vertices``; ``rrt``: one of ``rrt_n_vertices`` (or ``n_vertices``); ``apf``:
        none; ``optimize``: its bi-RRT seed, two trees of at most
        :data:`~ffplan.planning.registry.OPTIMIZE_SEED_VERTICES`.
        """
        return traits(self.algorithm).vertices(self.n_vertices, self.rrt_n_vertices)

    def value(self, key: str) -> Any:
        """The value of scenario key ``key`` (in the scenario's unit)."""
        spec = PLANNER_KEYS[key]
        return _get(self, spec.path)

    def with_values(self, **values: Any) -> PlannerSettings:
        """A copy with scenario keys replaced (``None`` values are ignored).

        Raises:
            KeyError: not a ``[planner]`` key.
            OptionError: a value its field does not allow, naming the scenario key.
        """
        out = self
        for key, value in values.items():
            if value is None:
                continue
            if key not in PLANNER_KEYS:
                raise KeyError(f"unknown [planner] key {key!r}; valid: "
                               f"{', '.join(sorted(PLANNER_KEYS))}")
            try:  # the options check their own fields (bounds, an even k_rk, a known method)
                out = _set(out, PLANNER_KEYS[key].path, value)
            except OptionError as err:
                raise OptionError(key, err.message) from None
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
    """One scenario key of ``[planner]``: the option field it sets.

    The field declares what it accepts (its :class:`~ffplan.bounds.Bound`: type, bounds,
    unit), so a value is checked the same way from a file, the CLI or the API.

    Attributes:
        path: the field it sets, dotted (``system.t_rk_s``).
    """

    path: str


#: every ``[planner]`` key and the field it sets (the field holds its unit and its checks)
PLANNER_KEYS: dict[str, PlannerKey] = {key: PlannerKey(path) for key, path in (
    ("algorithm", "algorithm"),
    ("n_vertices", "tree.n_vertices"),
    ("k_bi", "tree.k_bi"),
    ("batch_size", "tree.batch_size"),
    ("seed", "tree.seed"),
    ("max_iterations_factor", "tree.max_iterations_factor"),
    ("k_rk", "system.k_rk"),
    ("t_rk", "system.t_rk_s"),
    ("u_rrt", "system.u_rrt_nm"),
    ("g_rrt", "system.g_rrt"),
    ("zeta", "system.zeta"),
    ("attitude_range_deg", "system.attitude_range_deg"),
    ("joint_rate_range", "system.joint_rate_range"),
    ("omega_range", "system.omega_range"),
    ("control_subset", "system.control_subset"),
    ("collision", "collision.method"),
    ("h_rrt", "collision.h_rrt"),
    ("self_collision", "collision.self_collision"),
    ("clearance", "collision.margin_m"),
    ("self_clearance", "collision.self_margin_m"),
    ("desired_clearance", "desired_clearance_m"),
    ("smoothing_window", "smoothing_window"),
    ("exact_arrival", "exact_arrival"),
    ("rrt_n_vertices", "rrt_n_vertices"),
)}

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
