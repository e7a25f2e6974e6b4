"""Moving-average smoothing of a joint path (Alg. 1 l. 24) that keeps both end points."""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray


def moving_average(theta: FloatArray, window: int) -> FloatArray:
    """Centred moving average over ``window`` samples (odd), per joint.

    The path is extended by point reflection about each end (2·θ_0 − θ_k), so the average at an
    end equals the end point exactly and a path that is at rest at its ends stays at rest.

    Args:
        theta: (N, n) samples.
        window: samples in the window; 1 leaves the path unchanged; even values are rounded up.
    """
    theta = np.asarray(theta, dtype=float)
    if window <= 1 or theta.shape[0] < 3:
        return theta.copy()
    half = window // 2
    half = min(half, theta.shape[0] - 1)
    head = 2.0 * theta[0] - theta[half:0:-1]
    tail = 2.0 * theta[-1] - theta[-2 : -half - 2 : -1]
    ext = np.concatenate([head, theta, tail])
    csum = np.cumsum(np.concatenate([np.zeros((1, theta.shape[1])), ext]), axis=0)
    w = 2 * half + 1
    return (csum[w:] - csum[:-w]) / w
