"""numba's ``njit`` with an on-disk cache where one can be written, and without one elsewhere.

``cache=True`` makes numba look for a cache directory when a kernel is decorated: beside the
source (``__pycache__``), then under the user's home. A read-only install run with
``HOME=/nonexistent`` has neither, and numba raises at import ("no locator available"). Then
the kernels compile in memory on each run instead (``NUMBA_CACHE_DIR`` names a writable cache).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from numba import njit


def cached_njit(**options: Any) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(cache=True, **options)``, or without the cache where none can be written."""
    def decorate(fn: Callable[..., Any]) -> Any:
        try:
            return njit(cache=True, **options)(fn)
        except RuntimeError:  # no cache locator: a read-only install and no usable home
            return njit(cache=False, **options)(fn)
    return decorate
