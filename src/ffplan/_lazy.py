"""A package's names loaded on first use (PEP 562), so that importing it stays cheap.

``__getattr__ = lazy_names(__name__, {"plan": "ffplan.run.plan", ...})`` in a package's
``__init__``: ``package.plan`` and ``from package import plan`` import ``ffplan.run.plan``
then, once; the package's own import loads none of those modules.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from contextlib import AbstractContextManager, nullcontext
from typing import Any


def lazy_names(package: str, where: Mapping[str, str],
               guard: Callable[[], AbstractContextManager[Any]] = nullcontext
               ) -> Callable[[str], Any]:
    """A module ``__getattr__`` that imports each name of ``where`` from its module.

    Args:
        package: the package's ``__name__``.
        where: name → the module that defines it.
        guard: a context the imports run in (e.g. the signal handling while libraries load).
    """
    def module_getattr(name: str) -> Any:
        try:
            module = where[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        with guard():
            value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)  # the next look-up is a plain attribute
        return value

    return module_getattr


def names_of(table: Mapping[str, tuple[str, ...]]) -> dict[str, str]:
    """``{module: (name, ...)}`` → ``{name: module}`` (a table written module by module)."""
    return {name: module for module, names in table.items() for name in names}
