"""Why a plan failed, as typed reasons: one class per reason, with its numbers.

A :class:`Failure` is a frozen record; ``str(failure)`` is the sentence that ``summary.json``'s
``reason`` holds (several joined by "; "). Code that needs to know which reason it has asks
its type (``isinstance(f, ArrivalNotConverged)``), never its text. The reasons of the layers
above (the optimiser's, the orchestrator's tolerance checks) subclass :class:`Failure` where
they are raised.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


class Failure:
    """A reason a plan failed; ``str()`` gives the sentence summary.json's ``reason`` holds."""

    def __str__(self) -> str:
        raise NotImplementedError


@dataclass(frozen=True)
class TreesStopped(Failure):
    """The trees stopped short of their size: most extensions collided or left the limits.

    Attributes:
        sizes: vertices of each tree at the end.
        iterations: iterations run (for two trees; None: not reported).
    """

    sizes: tuple[int, ...]
    iterations: int | None = None

    def __str__(self) -> str:
        if len(self.sizes) == 1:
            return f"the tree stopped growing at {self.sizes[0]} vertices"
        return (f"trees stopped growing at {' / '.join(map(str, self.sizes))} vertices after "
                f"{self.iterations} iterations: most extensions violate the limits or collide")


@dataclass(frozen=True)
class TreesDidNotGrow(Failure):
    """No candidate of the trees was valid: the plan is the start state alone."""

    def __str__(self) -> str:
        return ("the trees did not grow: every candidate left the joint limits or collided")


@dataclass(frozen=True)
class DescentBlocked(Failure):
    """The potential field's descent hit an obstacle or a joint limit.

    Attributes:
        time_s: simulated time before it did (s).
    """

    time_s: float

    def __str__(self) -> str:
        return (f"the descent from the start hit an obstacle or a joint limit after"
                f" {self.time_s:.2f} s (raise the repulsion or the damping)")


@dataclass(frozen=True)
class FieldStopped(Failure):
    """The potential field came to rest away from the target.

    Attributes:
        error_m: the end-effector distance to the target (m).
        escapes: random walks tried.
    """

    error_m: float
    escapes: int

    def __str__(self) -> str:
        return (f"the potential field left the end effector {self.error_m:.4g} m from the target"
                f" (a local minimum; {self.escapes} random escapes)")


def reason_text(failures: Iterable[Failure]) -> str:
    """The failures as summary.json's ``reason``: their sentences joined by "; "."""
    return "; ".join(str(f) for f in failures)
