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


class OptionError(FfplanError, ValueError):
    """An options object was given a value its field does not allow.

    Attributes:
        field: the field's name (``k_rk``).
        message: what is wrong and what is valid, without the field's name.
    """

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message
