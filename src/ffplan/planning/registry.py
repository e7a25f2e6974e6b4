"""Planners by name: ``register(name, factory)``, ``get(name)``, ``names()``.

A factory makes a :class:`~ffplan.planning.planner.Planner` from its options
(``factory(options)``; ``factory()`` for the defaults): a planner class does. An entry may also
be a lazy reference ``"package.module:attribute"``, imported on the first :func:`get`, so
that registering a planner costs no import.

The registry knows ffplan's planners by name and by where each is defined, as references:
the three of this package (birrt, rrt, apf) and the ``optimize`` planner of
:mod:`ffplan.optimize`. A reference is a name, not an import: listing the planners
(``ffplan --help``, a scenario's ``[planner] algorithm`` checked) imports none of them, and
no layer registers a planner as a side effect of being imported. Another program's planner is
one :func:`register` call.

What the layers above need to know of a planner without importing it (the trees it grows,
for the memory estimate and the paper's tables; whether it reports tree growth as progress)
is its :class:`PlannerTraits` (:func:`traits`); no other module compares planner names.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ffplan.errors import ScenarioError

if TYPE_CHECKING:
    from ffplan.planning.planner import Planner

#: makes a planner from its options (None: the defaults)
PlannerFactory = Callable[..., "Planner"]

_ENTRIES: dict[str, PlannerFactory | str] = {
    "birrt": "ffplan.planning.birrt:BiRRTPlanner",
    "rrt": "ffplan.planning.rrt:RRTPlanner",
    "apf": "ffplan.planning.apf:APFPlanner",
    "optimize": "ffplan.optimize.planner:OptimizePlanner",
}
_RESOLVED: dict[str, PlannerFactory] = {}  # lazy entries once imported

#: vertices per tree of the ``optimize`` planner's bi-RRT seed, at most
OPTIMIZE_SEED_VERTICES = 3000


@dataclass(frozen=True)
class PlannerTraits:
    """What is known of a planner without importing it.

    Attributes:
        trees: trees it grows (2: bi-directional, 1: one tree, 0: none).
        size_key: the ``[planner]`` key of its tree size (``n_vertices``; RRT:
            ``rrt_n_vertices``, which defaults to ``n_vertices``).
        vertex_cap: most vertices per tree whatever the size (None: no cap).
        connects: it connects two trees and reports d_AB and n_AB (the paper's Tables IV-V).
        progress: its growth is reported as progress (a progress bar of vertices).
        moving_goals: it plans to a goal that moves (a capture of a moving target: path and
            timing together); the others plan to a still goal.
    """

    trees: int = 0
    size_key: str = "n_vertices"
    vertex_cap: int | None = None
    connects: bool = False
    progress: bool = False
    moving_goals: bool = False

    def vertices(self, n_vertices: int, rrt_n_vertices: int | None = None) -> int:
        """Vertices grown at most, over all its trees (memory, time)."""
        size = rrt_n_vertices or n_vertices if self.size_key == "rrt_n_vertices" \
            else n_vertices
        return self.trees * (size if self.vertex_cap is None else min(size, self.vertex_cap))


_TRAITS: dict[str, PlannerTraits] = {
    "birrt": PlannerTraits(trees=2, connects=True, progress=True),
    "rrt": PlannerTraits(trees=1, size_key="rrt_n_vertices", progress=True),
    "apf": PlannerTraits(progress=True),
    "optimize": PlannerTraits(trees=2, vertex_cap=OPTIMIZE_SEED_VERTICES, moving_goals=True),
}


def register(name: str, factory: PlannerFactory | str, *, replace: bool = False,
             traits: PlannerTraits | None = None) -> None:
    """Register a planner factory (or a lazy ``"module:attribute"`` reference to one).

    Args:
        name: the planner's name (a scenario's ``[planner] algorithm``).
        factory: ``factory(options) -> Planner``, or where to import it from.
        replace: allow replacing an existing entry (registering the same entry again is
            always allowed, so a module may register at every import).
        traits: what is known of it without importing it (None: no trees, no progress).

    Raises:
        ValueError: ``name`` is taken by another factory, or a reference is malformed.
    """
    if isinstance(factory, str) and factory.count(":") != 1:
        raise ValueError(f"planner reference {factory!r} is not 'package.module:attribute'")
    old = _ENTRIES.get(name)
    if old is not None and old != factory and not replace:
        raise ValueError(f"planner {name!r} is already registered ({_describe(old)})")
    _ENTRIES[name] = factory
    _RESOLVED.pop(name, None)
    if traits is not None:
        _TRAITS[name] = traits


def get(name: str) -> PlannerFactory:
    """The factory of planner ``name`` (a lazy entry is imported now).

    Raises:
        ScenarioError: no planner of that name (the message lists the registered ones).
    """
    try:
        entry = _ENTRIES[name]
    except (KeyError, TypeError):
        raise ScenarioError(f"unknown planner {name!r}; valid: {', '.join(names())}") from None
    if not isinstance(entry, str):
        return entry
    if name not in _RESOLVED:
        module, attribute = entry.split(":")
        _RESOLVED[name] = getattr(importlib.import_module(module), attribute)
    return _RESOLVED[name]


def make(name: str, options: Any = None) -> Planner:
    """Planner ``name`` made with ``options`` (None: its defaults)."""
    factory = get(name)
    return factory() if options is None else factory(options)


def traits(name: str) -> PlannerTraits:
    """The traits of planner ``name`` (the defaults for one registered without them)."""
    return _TRAITS.get(name, PlannerTraits())


def names() -> list[str]:
    """The registered planners' names, sorted."""
    return sorted(_ENTRIES)


def _describe(entry: PlannerFactory | str) -> str:
    if isinstance(entry, str):
        return entry
    return f"{getattr(entry, '__module__', '?')}:{getattr(entry, '__qualname__', entry)}"
