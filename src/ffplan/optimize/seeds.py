"""A seed path as the optimiser's first samples: waypoints resampled uniformly in arc length.

The seeds themselves come from :mod:`.planner` (the straight joint path, the bi-RRT's), from
the kinematic RRT-Connect (:func:`ffplan.planning.rrt_connect.rrt_connect`, its edges checked
by :class:`.edges.EdgeChecker`) and from the cyclic seeds (:mod:`.loops`).
"""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray


def resample(path: FloatArray, count: int) -> tuple[FloatArray, FloatArray]:
    """(u, samples) of a waypoint path at ``count`` points uniform in arc length."""
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    u = s / s[-1] if s[-1] > 0 else np.linspace(0.0, 1.0, path.shape[0])
    uu = np.linspace(0.0, 1.0, count)
    out = np.column_stack([np.interp(uu, u, path[:, j]) for j in range(path.shape[1])])
    return uu, out
