"""What a planner needs from a system (the OMPL-style state space + propagator + validity).

The planners in this package talk only to this protocol; the free-floating chaser
(:class:`ffplan.dynamics.system.FreeFloatingSystem`) and the toy systems in the tests implement
it. States are flat float vectors of length ``dim``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ffplan._types import BoolArray, FloatArray


class PlanningSystem(Protocol):
    """A kinodynamic system the RRT planners can grow trees in."""

    dim: int
    control_dim: int

    @property
    def n_controls(self) -> int:
        """Candidate controls tried per extension."""
        ...

    def control_signs(self, count: int) -> FloatArray:
        """The controls to try for ``count`` extensions, shape (count, n_controls, control_dim)."""
        ...

    def sample(self, rng: np.random.Generator, count: int) -> FloatArray:
        """``count`` random states, shape (count, dim)."""
        ...

    def distance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Metric between states (eq. 21 for the chaser), broadcasting over leading axes."""
        ...

    def embed(self, s: FloatArray) -> FloatArray:
        """A Euclidean embedding e with ‖e(a) − e(b)‖ ≤ distance(a, b).

        A system whose metric is a sum of norms may also expose ``embed_groups`` (sizes of the
        embedding's consecutive groups, with Σ_g ‖e_g(a) − e_g(b)‖ ≤ distance(a, b)); the
        nearest-neighbour search then prunes with that tighter bound.
        """
        ...

    def propagate(
        self, states: FloatArray, direction: FloatArray, signs: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Candidates (B, k, dim) from each state under each control, and the controls."""
        ...

    def is_valid(self, s: FloatArray) -> BoolArray:
        """Constraint check (limits, collisions) of states (M, dim)."""
        ...
