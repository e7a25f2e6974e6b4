"""Kinodynamic planning with no domain imports: roles, planners, trees, nearest neighbours.

Extension points:

* a new system implements the roles of :mod:`ffplan.planning.roles` (:class:`StateSpace`,
  :class:`ControlSet`, :class:`Propagator` / :class:`RecordingPropagator`,
  :class:`ValidityChecker`; :class:`WorkspaceSystem` for the potential field;
  :class:`~ffplan.planning.rrt_connect.MotionValidator` for the kinematic RRT-Connect of
  :mod:`ffplan.planning.rrt_connect`);
* a new planner implements :class:`Planner` (``solve(problem, progress) -> Solution``)
  and is registered by name (:func:`register`; :func:`get`, :func:`make`, :func:`names`).

Built-in planners: ``birrt`` (:class:`BiRRTPlanner`, the paper's), ``rrt``
(:class:`RRTPlanner`) and ``apf`` (:class:`APFPlanner`), the baselines of section 5.

The names load on first use: importing the package (or its registry, to list the planners)
compiles no kernel.
"""

from typing import TYPE_CHECKING

from ffplan._lazy import lazy_names, names_of

if TYPE_CHECKING:
    from ffplan.planning.apf import APFOptions, APFPlanner
    from ffplan.planning.birrt import BiRRTOptions, BiRRTPlanner
    from ffplan.planning.failures import (
        DescentBlocked,
        Failure,
        FieldStopped,
        TreesDidNotGrow,
        TreesStopped,
        reason_text,
    )
    from ffplan.planning.planner import (
        FieldRecord,
        PlannedPath,
        Planner,
        PlanningProblem,
        ProgressFn,
        ScoreFn,
        Solution,
        StateProblem,
        Timings,
        TreeRecord,
        need,
    )
    from ffplan.planning.registry import PlannerFactory, get, make, names, register
    from ffplan.planning.retrace import (
        JointPath,
        branch_path,
        connect_trees,
        connected_path,
        dense_edges,
    )
    from ffplan.planning.roles import (
        ControlSet,
        EmbeddingSpec,
        PlanningSystem,
        Propagator,
        RecordingPropagator,
        StateSpace,
        ValidityChecker,
        WorkspaceQuantities,
        WorkspaceSystem,
    )
    from ffplan.planning.rrt import RRTOptions, RRTPlanner
    from ffplan.planning.tree import Tree

#: the module of each name
_WHERE = names_of({
    "ffplan.planning.apf": ("APFOptions", "APFPlanner"),
    "ffplan.planning.birrt": ("BiRRTOptions", "BiRRTPlanner"),
    "ffplan.planning.failures": (
        "DescentBlocked", "Failure", "FieldStopped", "TreesDidNotGrow", "TreesStopped",
        "reason_text"),
    "ffplan.planning.planner": (
        "FieldRecord", "PlannedPath", "Planner", "PlanningProblem", "ProgressFn", "ScoreFn",
        "Solution", "StateProblem", "Timings", "TreeRecord", "need"),
    "ffplan.planning.registry": ("PlannerFactory", "get", "make", "names", "register"),
    "ffplan.planning.retrace": (
        "JointPath", "branch_path", "connect_trees", "connected_path", "dense_edges"),
    "ffplan.planning.roles": (
        "ControlSet", "EmbeddingSpec", "PlanningSystem", "Propagator", "RecordingPropagator",
        "StateSpace", "ValidityChecker", "WorkspaceQuantities", "WorkspaceSystem"),
    "ffplan.planning.rrt": ("RRTOptions", "RRTPlanner"),
    "ffplan.planning.tree": ("Tree",),
})

if not TYPE_CHECKING:
    __getattr__ = lazy_names(__name__, _WHERE)

__all__ = [
    "APFOptions",
    "APFPlanner",
    "BiRRTOptions",
    "BiRRTPlanner",
    "ControlSet",
    "DescentBlocked",
    "EmbeddingSpec",
    "Failure",
    "FieldRecord",
    "FieldStopped",
    "JointPath",
    "PlannedPath",
    "Planner",
    "PlannerFactory",
    "PlanningProblem",
    "PlanningSystem",
    "ProgressFn",
    "Propagator",
    "RRTOptions",
    "RRTPlanner",
    "RecordingPropagator",
    "ScoreFn",
    "Solution",
    "StateProblem",
    "StateSpace",
    "Timings",
    "Tree",
    "TreeRecord",
    "TreesDidNotGrow",
    "TreesStopped",
    "ValidityChecker",
    "WorkspaceQuantities",
    "WorkspaceSystem",
    "branch_path",
    "connect_trees",
    "connected_path",
    "dense_edges",
    "get",
    "make",
    "names",
    "need",
    "reason_text",
    "register",
]
