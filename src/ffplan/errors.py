"""Error types: every failure ffplan reports to a user is one of these."""


class FfplanError(Exception):
    """Base class of all ffplan errors."""


class ScenarioError(FfplanError):
    """A scenario or campaign file is missing, malformed or inconsistent."""


class ModelError(FfplanError):
    """A robot model cannot be loaded or does not fit a free-floating chaser."""


class InfeasibleStartError(FfplanError):
    """The start or goal state violates joint limits or collides."""


class UnreachableGoalError(FfplanError):
    """No joint configuration reaches the requested goal."""


class OutputError(FfplanError):
    """The run directory cannot be written or read."""
