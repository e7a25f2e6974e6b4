"""One interface for every planner: ``Planner.solve(problem, progress) -> Solution``.

A :class:`PlanningProblem` is what the planners of this package read from a task: the start
and goal states, the system's roles (:mod:`ffplan.planning.roles`), a goal score for planners
that end at the best vertex they found, a workspace system and target for the potential field,
and the coordinates a path is given in. The chaser's task
(:class:`ffplan.task.Task`) provides all of them; :class:`StateProblem` is one given by its
states alone (abstract systems, tests). Each planner reads the fields it needs and says which
one is missing otherwise (:func:`need`). Its options (seed included) are given when it is made,
by the factory of :mod:`ffplan.planning.registry`.

Every planner returns a :class:`Solution`: the path it leaves for the trajectory stage (joint
samples and their nominal timing), typed failure reasons (:mod:`ffplan.planning.failures`) and
its diagnostics as typed records (:class:`TreeRecord`, :class:`FieldRecord`, the optimiser's
steering), looked up by type (:meth:`Solution.record`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, TypeVar

import numpy as np

from ffplan._types import FloatArray
from ffplan.planning.failures import Failure, reason_text
from ffplan.planning.retrace import Coordinates
from ffplan.planning.roles import PlanningSystem, WorkspaceSystem
from ffplan.planning.tree import Tree

#: progress callback: (work done, work planned, best value so far, e.g. d_AB or an error)
ProgressFn = Callable[[int, int, float], None]
#: a goal score of states (M, dim) → (M,), lower is better
ScoreFn = Callable[[FloatArray], FloatArray]

R = TypeVar("R")


class PlanningProblem(Protocol):
    """What the planners of this package read from a task (None: not given)."""

    @property
    def start_state(self) -> FloatArray:
        """x(0) (dim,)."""
        ...

    @property
    def system(self) -> PlanningSystem | None:
        """The tree planners' system (state space, controls, propagator, validity)."""
        ...

    @property
    def goal_state(self) -> FloatArray | None:
        """x(t_f) (dim,), for planners that connect to it (bi-RRT)."""
        ...

    @property
    def goal_score(self) -> ScoreFn | None:
        """Lower is better, for planners that end at their best vertex (RRT)."""
        ...

    @property
    def workspace(self) -> WorkspaceSystem | None:
        """The potential field's system (APF)."""
        ...

    @property
    def target_position(self) -> FloatArray | None:
        """The end-effector target (d,), m (APF)."""
        ...

    @property
    def coordinates(self) -> Coordinates | None:
        """The path's coordinates of states (None: the states themselves)."""
        ...


@dataclass(frozen=True)
class StateProblem:
    """A problem given by its states and roles (see :class:`PlanningProblem`)."""

    start_state: FloatArray
    system: PlanningSystem | None = None
    goal_state: FloatArray | None = None
    goal_score: ScoreFn | None = None
    workspace: WorkspaceSystem | None = None
    target_position: FloatArray | None = None
    coordinates: Coordinates | None = None


def need(problem: PlanningProblem, name: str, planner: str) -> Any:
    """The field ``name`` of a problem, or a ValueError saying that ``planner`` needs it."""
    value = getattr(problem, name, None)
    if value is None:
        raise ValueError(f"the {planner} planner needs the problem's {name}")
    return value


def path_coordinates(problem: PlanningProblem) -> Coordinates:
    """The problem's path coordinates (the identity when it gives none)."""
    coordinates = problem.coordinates
    return coordinates if coordinates is not None else (lambda s: np.asarray(s, dtype=float))


@dataclass
class Timings:
    """Wall time (s) spent in each part of planning."""

    dynamics: float = 0.0
    collision: float = 0.0
    nearest: float = 0.0
    total: float = 0.0


@dataclass(frozen=True)
class PlannedPath:
    """What a planner leaves for the trajectory stage: a joint path and its nominal timing.

    Attributes:
        t: nominal sample times (N,), s.
        theta: path coordinates (N, n) (the chaser: joints, rad).
        t_connect: time of the connection of two trees (exact arrival corrects it); None.
        smooth: average the path (tree paths) or keep it (integrated or optimised paths).
        default_peak_rate: the peak joint rate (rad/s) to time the path at when the task
            gives no duration or torque limits (None: the path's own timing).
        dtheta, ddtheta: the rates (N, n) and accelerations of a path that is timed already
            (a capture arrives moving at t_c): the trajectory stage keeps its timing (None:
            it is timed there, at rest at both ends).
    """

    t: FloatArray
    theta: FloatArray
    t_connect: float | None = None
    smooth: bool = True
    default_peak_rate: float | None = None
    dtheta: FloatArray | None = None
    ddtheta: FloatArray | None = None

    @property
    def grew(self) -> bool:
        """Whether the path has two samples or more over a positive time."""
        return np.asarray(self.t).size >= 2 and float(np.ptp(self.t)) > 0.0


@dataclass(frozen=True)
class TreeRecord:
    """The trees a tree planner grew.

    Attributes:
        trees: tree A (forward) and, for the bi-directional planner, tree B (backward).
        pair: closest vertices (index in A, index in B); one tree: (selected vertex, −1).
        d_ab: distance of the closest pair (eq. 21); one tree: the goal score of the selected
            vertex.
        n_ab: tree size when that pair was found.
        d_ab_history: (tree size, d_AB) each time the closest pair improved.
    """

    trees: list[Tree]
    pair: tuple[int, int]
    d_ab: float
    n_ab: int
    d_ab_history: list[tuple[int, float]] = field(default_factory=list)

    @property
    def sizes(self) -> list[int]:
        """Vertices of each tree."""
        return [t.size for t in self.trees]


@dataclass(frozen=True)
class FieldRecord:
    """The potential field's descent (APF).

    Attributes:
        states: the simulated states (N, dim); controls: the joint torques of each step
            (N − 1, n), N·m.
        escapes: random walks from local minima.
        simulated_steps: RK4 steps simulated (those cut off included).
        min_distance_m: the smallest pair distance met (m).
        planner_end_effector_error_m: the descent's own end-effector error (m).
    """

    states: FloatArray
    controls: FloatArray
    escapes: int
    simulated_steps: int
    min_distance_m: float
    planner_end_effector_error_m: float

    @property
    def sizes(self) -> list[int]:
        """The motion as a one-branch tree of its states."""
        return [int(self.states.shape[0])]

    def to_json(self) -> dict[str, float | int]:
        """summary.json's ``apf`` block."""
        return {"escapes": self.escapes, "simulated_steps": self.simulated_steps,
                "min_distance_m": self.min_distance_m,
                "planner_end_effector_error_m": self.planner_end_effector_error_m}


@dataclass(frozen=True)
class Solution:
    """What a planner returns.

    Attributes:
        path: the path it leaves (a tree path, a simulated motion or an optimised path).
        failures: why it did not do what it set out to (empty: it did: the trees reached
            their size, the field came to rest at the target, the optimiser met the goal).
        iterations: iterations run (APF: simulated steps; optimize: QP iterations).
        timings: time split (s).
        records: the typed diagnostics (:class:`TreeRecord`, :class:`FieldRecord`, the
            optimiser's steering result, the arrival stage's).
    """

    path: PlannedPath
    failures: tuple[Failure, ...]
    iterations: int
    timings: Timings
    records: tuple[object, ...] = ()

    @property
    def success(self) -> bool:
        """Whether the planner did what it set out to."""
        return not self.failures

    @property
    def reason(self) -> str:
        """The failures' sentences joined by "; " ("" on success)."""
        return reason_text(self.failures)

    def record(self, kind: type[R]) -> R | None:
        """The record of type ``kind`` (None: the planner left none)."""
        return next((r for r in self.records if isinstance(r, kind)), None)

    def failed(self, *failures: Failure) -> Solution:
        """The same solution with more failures."""
        return dataclasses.replace(self, failures=self.failures + failures)

    def with_records(self, *records: object) -> Solution:
        """The same solution with more records (a stage after the planner)."""
        return dataclasses.replace(self, records=self.records + records)


class Planner(Protocol):
    """A planner made with its options: one :meth:`solve` per problem."""

    def solve(self, problem: PlanningProblem, progress: ProgressFn | None = None
              ) -> Solution:
        """Plan ``problem``; ``progress`` is called as the work advances."""
        ...
