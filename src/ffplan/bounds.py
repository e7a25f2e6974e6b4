"""What an option field accepts, declared once with the field and checked when it is set.

A field of an options dataclass declares its :class:`Bound` in its metadata
(``n_vertices: int = bounded(50_000, Bound(int, minimum=2))``) and the dataclass calls
:func:`check_fields` in ``__post_init__``: a scenario file, a CLI override, ``with_overrides``
and a dataclass built directly all go through the same checks, and a value is stored
normalised (``50.0`` → ``50``, a list → a tuple of floats). Scenario keys outside the options
use the same :meth:`Bound.accept`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from numbers import Integral, Real
from typing import Any

from ffplan.errors import OptionError

#: integers beyond this in size overflow numpy's int64 arithmetic somewhere
MAX_INTEGER = 2**53
#: why a tree needs two vertices (the bound of every vertex count)
ONE_VERTEX = "a tree of one vertex is only its root"


@dataclass(frozen=True)
class Bound:
    """The values a field accepts; messages say what is valid, without the field's name.

    Attributes:
        kind: ``int``, ``float``, ``bool`` or ``str``.
        above / below: strict bounds; minimum / maximum: inclusive bounds.
        length: a vector of this many numbers (stored as a tuple of floats).
        optional: ``None`` is accepted (unset).
        choices: the valid strings (called when checked: known at run time).
        noun: what a string names, for "unknown planner 'x'".
        check: one more rule: returns a message when the value breaks it.
        unit / why: said with a bound (``must be ≥ 0 (m)``).
    """

    kind: type = float
    above: float | None = None
    minimum: float | None = None
    maximum: float | None = None
    below: float | None = None
    length: int | None = None
    optional: bool = False
    choices: Callable[[], tuple[str, ...]] | None = None
    noun: str = "value"
    check: Callable[[Any], str | None] | None = None
    unit: str = ""
    why: str = ""

    def accept(self, value: Any) -> Any:
        """The value as stored; raises ValueError with the message of what is wrong."""
        if value is None and self.optional:
            return None
        if self.kind is bool:
            if not isinstance(value, bool):
                raise ValueError(f"expected true or false, got {show(value)}")
            return value
        if self.kind is str:
            return self._string(value)
        out = self._vector(value) if self.length is not None else self._number(value)
        message = self.check(out) if self.check else None
        if message:
            raise ValueError(message)
        return out

    def _string(self, value: Any) -> str:
        if not isinstance(value, str):
            raise ValueError(f"expected a string, got {show(value)}")
        valid = self.choices() if self.choices else None
        if valid is not None and value not in valid:
            raise ValueError(f"unknown {self.noun} {value!r}; valid: {', '.join(valid)}")
        return value

    def _vector(self, value: Any) -> tuple[float, ...]:
        if not isinstance(value, list | tuple) or not all(_is_number(x) for x in value):
            raise ValueError(f"expected a list of numbers, got {show(value)}")
        if len(value) != self.length:
            raise ValueError(f"expected {self.length} values, got {len(value)}")
        if not all(_finite(x) for x in value):
            raise ValueError("values must be finite")
        if self.maximum is not None and any(x > self.maximum for x in value):
            raise ValueError(f"values must be ≤ {self.maximum:g}{self._why()}, got "
                             f"{show(list(value))}")
        return tuple(float(x) for x in value)

    def _number(self, value: Any) -> int | float:
        if not _is_number(value):
            raise ValueError(f"expected a number, got {show(value)}")
        integral = isinstance(value, Integral)
        if self.kind is int and not integral and not float(value).is_integer():
            raise ValueError(f"expected an integer, got {show(value)}")
        if not _finite(value):
            raise ValueError(f"expected a finite number, got {show(value)}")
        self._bounds(value)
        if (integral or self.kind is int) and abs(value) > MAX_INTEGER:
            raise ValueError(f"must be at most 2**53 in size, got {show(value)}")
        return int(value) if self.kind is int else float(value)

    def _bounds(self, value: Any) -> None:
        why = self._why()
        if self.above is not None and not value > self.above:
            raise ValueError(f"must be > {self.above:g}{self._why(unit=False)}, got "
                             f"{show(value)}")
        if self.minimum is not None and value < self.minimum:
            raise ValueError(f"must be ≥ {self.minimum:g}{why}, got {show(value)}")
        if self.maximum is not None and value > self.maximum:
            raise ValueError(f"must be ≤ {self.maximum:g}{why}, got {show(value)}")
        if self.below is not None and not value < self.below:
            raise ValueError(f"must be < {self.below:g}{self._why(unit=False)}, got "
                             f"{show(value)}")

    def _why(self, unit: bool = True) -> str:
        text = self.why or (self.unit if unit else "")
        return f" ({text})" if text else ""


def bounded(default: Any, bound: Bound) -> Any:
    """A dataclass field with a default and its bound (checked by :func:`check_fields`)."""
    return field(default=default, metadata={"bound": bound})


def check_fields(options: Any) -> None:
    """Check and normalise every bounded field of a (frozen) dataclass, in ``__post_init__``.

    Raises:
        OptionError: naming the field, with what is valid.
    """
    for f in fields(options):
        bound = f.metadata.get("bound")
        if bound is None:
            continue
        try:
            value = bound.accept(getattr(options, f.name))
        except ValueError as err:
            raise OptionError(f.name, str(err)) from None
        object.__setattr__(options, f.name, value)


def show(value: Any) -> str:
    """A value for a message, cut short (a 400-digit integer is not printed whole)."""
    text = repr(value)
    if isinstance(value, Integral) and len(text) > 30:
        return f"a {len(text.lstrip('-'))}-digit integer"
    return text if len(text) <= 80 else f"{text[:77]}..."


def _is_number(x: Any) -> bool:
    return isinstance(x, Real) and not isinstance(x, bool)


def _finite(x: Any) -> bool:
    if isinstance(x, Integral):
        return True  # an integer is finite at any size (float() would overflow)
    return math.isfinite(float(x))
