"""Why the steering optimiser failed, as typed reasons (see :mod:`ffplan.planning.failures`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffplan.planning.failures import Failure


@dataclass(frozen=True)
class NoSeedPath(Failure):
    """Every seed collided or left the joint limits: nothing was steered."""

    def __str__(self) -> str:
        return "no seed path: every seed collides or leaves the joint limits"


@dataclass(frozen=True)
class GoalNotReached(Failure):
    """No seed reached the goal.

    Attributes:
        closest: the seed of the closest attempt.
        residual_deg: the attitude goal it left (°; inf: it did not converge).
        limiter: what held it back (a clearance, a joint limit, the polish).
        tried: the seeds tried, in order.
    """

    closest: str
    residual_deg: float
    limiter: str
    tried: tuple[str, ...]

    def __str__(self) -> str:
        left = (f"left {self.residual_deg:.3g}° of the attitude goal"
                if np.isfinite(self.residual_deg) else "did not converge")
        what = self.limiter or "it did not reach the goal"
        n = len(self.tried)
        return (f"no seed reached the goal; the closest attempt ({self.closest}) "
                f"{left}, {what} ({n} seed{'s' if n > 1 else ''} tried: "
                f"{', '.join(self.tried)}; another search may still find a way)")


@dataclass(frozen=True)
class BudgetSpent(Failure):
    """The search ran out of its counted budget before every seed was tried.

    Attributes:
        max_iterations: the budget (QP iterations of one call).
        then: the failure of what was tried.
    """

    max_iterations: int
    then: Failure

    def __str__(self) -> str:
        return (f"the search ran out of its budget of {self.max_iterations} QP iterations "
                f"before every seed was tried: {self.then}")
