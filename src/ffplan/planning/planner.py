"""One interface for every planner: ``Planner.solve(problem, progress) -> PlannerResult``.

A :class:`PlanningProblem` holds what a planner may need: the system's roles
(:mod:`ffplan.planning.roles`), the start and goal states, a goal score for planners that end
at the best vertex they found, a workspace system and target for the potential field, and an
opaque ``context`` for planners of layers above this package (the ``optimize`` planner reads
the domain problem from it). Each planner reads the fields it needs and says which one is
missing otherwise. Its options (seed included) are given when it is made, by the factory of
:mod:`ffplan.planning.registry`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from ffplan._types import FloatArray
from ffplan.planning.roles import PlanningSystem, WorkspaceSystem
from ffplan.planning.tree import Tree

#: progress callback: (work done, work planned, best value so far, e.g. d_AB or an error)
ProgressFn = Callable[[int, int, float], None]
#: a goal score of states (M, dim) → (M,), lower is better
ScoreFn = Callable[[FloatArray], FloatArray]


@dataclass(frozen=True)
class PlanningProblem:
    """What to plan: the system and where to go.

    Attributes:
        start: start state x(0) (dim,).
        system: the tree planners' system (state space, controls, propagator, validity).
        goal: goal state x(t_f) (dim,), for planners that connect to it (bi-RRT).
        goal_score: lower is better, for planners that end at their best vertex (RRT: the
            end-effector distance to the target for the chaser).
        workspace: the potential field's system (APF).
        target_position: the end-effector target (d,), m (APF).
        context: the domain problem this one was made from, for planners of upper layers;
            the planners of this package never read it.
    """

    start: FloatArray
    system: PlanningSystem | None = None
    goal: FloatArray | None = None
    goal_score: ScoreFn | None = None
    workspace: WorkspaceSystem | None = None
    target_position: FloatArray | None = None
    context: object | None = None

    def need(self, name: str, planner: str) -> Any:
        """The field ``name``, or a ValueError saying that ``planner`` needs it."""
        value = getattr(self, name)
        if value is None:
            raise ValueError(f"the {planner} planner needs PlanningProblem.{name}")
        return value


@dataclass
class Timings:
    """Wall time (s) spent in each part of planning."""

    dynamics: float = 0.0
    collision: float = 0.0
    nearest: float = 0.0
    total: float = 0.0


@dataclass(frozen=True)
class StatePath:
    """A motion a planner produced directly (not through trees), sampled uniformly in time.

    Attributes:
        t_s: sample times (N,), s.
        states: states (N, dim), the first the start state.
        controls: control applied over each step (N − 1, control_dim) (APF: joint torques, N·m).
    """

    t_s: FloatArray
    states: FloatArray
    controls: FloatArray


@dataclass
class PlannerResult:
    """Outcome of a planner.

    Attributes:
        success: the planner did what it set out to (tree planners: the trees reached their
            size; APF: the end effector came to rest at the target).
        reason: why not, when ``success`` is False.
        trees: tree A (forward) and, for the bi-directional planner, tree B (backward); empty
            for planners that give a :attr:`path`.
        pair: closest vertices (index in A, index in B); one tree: (selected vertex, −1);
            (−1, −1) without trees.
        d_ab: distance of the closest pair (eq. 21); one tree: the goal score of the selected
            vertex; ``None`` when not defined (APF).
        n_ab: tree size when that pair was found (0 without trees).
        iterations: iterations run (APF: simulated steps).
        timings: time split.
        d_ab_history: (tree size, d_AB) each time the closest pair improved.
        path: the motion, for planners that produce one directly (APF).
        report: planner-specific figures, JSON-ready (APF: escapes, simulated steps, minimum
            clearance, its end-effector error).
    """

    success: bool
    reason: str
    trees: list[Tree]
    pair: tuple[int, int]
    d_ab: float | None
    n_ab: int
    iterations: int
    timings: Timings
    d_ab_history: list[tuple[int, float]] = field(default_factory=list)
    path: StatePath | None = None
    report: dict[str, Any] = field(default_factory=dict)


class Planner(Protocol):
    """A planner made with its options: one :meth:`solve` per problem."""

    def solve(self, problem: PlanningProblem, progress: ProgressFn | None = None
              ) -> PlannerResult:
        """Plan ``problem``; ``progress`` is called as the work advances."""
        ...
