"""Replays (Meshcat) and the paper's figures (matplotlib) of a run directory.

The names below are imported on first use, so that ``import ffplan.viz`` pulls in neither
matplotlib nor meshcat.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "RunData": "ffplan.viz.run_data",
    "load_run_data": "ffplan.viz.run_data",
    "mass_case_figures": "ffplan.viz.fig_cases",
    "paper_figures": "ffplan.viz.figures",
    "replay_html": "ffplan.viz.replay",
    "serve_replay": "ffplan.viz.replay",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'ffplan.viz' has no attribute {name!r}")
