"""What a planner needs from a system, as OMPL keeps it: four roles behind typing.Protocols.

* :class:`StateSpace`: sampling, the metric and its Euclidean embedding (with an explicit
  :class:`EmbeddingSpec` for the nearest-neighbour search);
* :class:`ControlSet`: the candidate controls of an extension, drawn from the planner's
  random generator (controls are opaque arrays to the planners);
* :class:`Propagator`: candidates of states under controls, forward or backward in time, and
  (:class:`RecordingPropagator`) the intermediate states of an edge, for retracing;
* :class:`ValidityChecker`: limits and collisions of states.

The tree planners take one object that plays all four (:class:`PlanningSystem`): the
free-floating chaser (:class:`ffplan.dynamics.system.FreeFloatingSystem`) and the toy systems
of the tests. States are flat float vectors of length ``dim``.

The potential-field planner works in the physical space instead and takes a
:class:`WorkspaceSystem` (the chaser's: :class:`ffplan.dynamics.workspace.ChaserWorkspace`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ffplan._types import BoolArray, FloatArray


@dataclass(frozen=True)
class EmbeddingSpec:
    """How a state space's embedding bounds (and, with ``kinds``, gives) its metric.

    Attributes:
        groups: sizes of the embedding's consecutive groups, one per term of a sum-of-norms
            metric, with Σ_g ‖e_g(a) − e_g(b)‖ ≤ distance(a, b); the nearest-neighbour search
            prunes with that bound. ``None``: one group (‖e(a) − e(b)‖ ≤ distance(a, b)).
        kinds: per group, how its term follows from the embedding exactly ("euclidean",
            "circle" or "rotation": see :mod:`ffplan.planning._nn_kernel`); when given, queries
            run compiled on the embeddings and the metric must equal Σ_g term_g. ``None``:
            queries call :meth:`StateSpace.distance`. The search checks them.
        n_threads: threads of a compiled nearest-neighbour query (``None``: one); the answers
            do not depend on it.
    """

    groups: tuple[int, ...] | None = None
    kinds: tuple[str, ...] | None = None
    n_threads: int | None = None


class StateSpace(Protocol):
    """States, their metric and a Euclidean embedding that bounds it from below."""

    dim: int

    @property
    def embedding(self) -> EmbeddingSpec:
        """How :meth:`embed` bounds the metric (groups, kinds, query threads)."""
        ...

    def sample(self, rng: np.random.Generator, count: int) -> FloatArray:
        """``count`` random states (count, dim), drawn from ``rng``."""
        ...

    def distance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Metric between states (eq. 21 for the chaser), broadcasting over leading axes."""
        ...

    def embed(self, s: FloatArray) -> FloatArray:
        """A Euclidean embedding e with ‖e(a) − e(b)‖ ≤ distance(a, b) (see :attr:`embedding`)."""
        ...


class ControlSet(Protocol):
    """The candidate controls of an extension; each is an opaque vector of ``control_dim``."""

    control_dim: int

    @property
    def n_controls(self) -> int:
        """Candidate controls tried per extension."""
        ...

    def draw_controls(self, rng: np.random.Generator, count: int) -> FloatArray:
        """The controls to try for ``count`` extensions, (count, n_controls, control_dim).

        A set that tries every control each time returns them without drawing from ``rng``;
        a random subset is drawn from ``rng``, the planner's seeded generator.
        """
        ...


class Propagator(Protocol):
    """Motion of states under controls, forward (+1) or backward (−1) in time."""

    def propagate(self, states: FloatArray, direction: FloatArray, controls: FloatArray
                  ) -> tuple[FloatArray, FloatArray]:
        """Candidates of every state under each of its controls.

        Args:
            states: start states (B, dim).
            direction: time direction per row (B,), +1 or −1.
            controls: controls per row (B, k, control_dim).

        Returns:
            candidates (B, k, dim) and the controls (B, k, control_dim).
        """
        ...


class RecordingPropagator(Propagator, Protocol):
    """A propagator that also gives the states along an edge (for retracing tree paths)."""

    @property
    def record_step_s(self) -> float:
        """Time between two recorded states, s."""
        ...

    def record(self, states: FloatArray, direction: FloatArray, controls: FloatArray
               ) -> FloatArray:
        """States after every step of each edge, (B, steps, dim), the last one its end.

        Args:
            states: start states (B, dim).
            direction: time direction per row (B,), +1 or −1.
            controls: one control per row (B, control_dim).
        """
        ...


class ValidityChecker(Protocol):
    """Constraints of states (limits, collisions)."""

    def is_valid(self, s: FloatArray) -> BoolArray:
        """Whether each state (M, dim) satisfies the constraints, (M,)."""
        ...


class PlanningSystem(StateSpace, ControlSet, RecordingPropagator, ValidityChecker, Protocol):
    """A kinodynamic system the tree planners grow trees in: all four roles in one object."""


class WorkspaceQuantities(Protocol):
    """Workspace quantities at one state (see :mod:`ffplan.dynamics.workspace`)."""

    @property
    def ee_position(self) -> FloatArray:
        """End-effector position (d,), m."""
        ...

    @property
    def ee_jacobian(self) -> FloatArray:
        """Generalised Jacobian of the end-effector position (d, n), m/rad."""
        ...

    @property
    def distances(self) -> FloatArray:
        """Distances of the checked pairs (k,), m."""
        ...

    @property
    def distance_gradients(self) -> FloatArray:
        """∂ρ/∂θ of each pair (k, n), m/rad."""
        ...


class WorkspaceSystem(Protocol):
    """What the potential field needs from a system: kinematics, clearances, one step."""

    n_joints: int
    lower: FloatArray
    upper: FloatArray

    def theta(self, state: FloatArray) -> FloatArray:
        """Joint positions (n,) of a state, rad."""
        ...

    def joint_rates(self, state: FloatArray) -> FloatArray:
        """Joint rates (n,) of a state, rad/s."""
        ...

    def evaluate(self, state: FloatArray, influence_m: float = ...) -> WorkspaceQuantities:
        """End-effector position, its generalised Jacobian, distances and their gradients.

        Gradients are needed only for pairs closer than ``influence_m`` (others may be zero).
        """
        ...

    def step(self, state: FloatArray, tau_nm: FloatArray, damping_nms: float,
             dt_s: float) -> FloatArray:
        """One integration step of the dynamics under joint torques and damping."""
        ...
