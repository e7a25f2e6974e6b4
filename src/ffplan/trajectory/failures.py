"""Why the exact arrival failed, as a typed reason (see :mod:`ffplan.planning.failures`)."""

from __future__ import annotations

from dataclasses import dataclass

from ffplan.planning.failures import Failure


@dataclass(frozen=True)
class ArrivalNotConverged(Failure):
    """The exact-arrival correction did not close the connection gap (and no stage did).

    Attributes:
        detail: the correction's own account (its ``ArrivalResult.reason``: "exact arrival
            did not converge: ..." and what held it back).
    """

    detail: str

    def __str__(self) -> str:
        return self.detail
