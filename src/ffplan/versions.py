"""Versions of ffplan and the libraries a result depends on."""

from __future__ import annotations

import platform
from importlib import metadata


def versions() -> dict[str, str]:
    """Installed versions of ffplan, Pinocchio, coal, numpy, scipy and Python."""
    out = {"python": platform.python_version()}
    for dist in ("ffplan", "pin", "coal", "numpy", "scipy"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out
