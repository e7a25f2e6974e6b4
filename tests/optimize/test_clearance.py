"""The clearance rows of the bounded evaluation against computing every pair at every sample."""

from __future__ import annotations

import numpy as np
from tests.optimize.conftest import with_gap

from ffplan.optimize.path import SplinePath
from ffplan.optimize.problem import SteerProblem


def test_bounded_proximity_equals_every_pair():
    """Along a sequence of steps (small and large), the rows, their distances and the close
    per-sample minima are those of a full evaluation; the minima elsewhere are lower bounds."""
    _, p = with_gap("ur5_capture", 3.0, (1.0, 0.0, 1.0))
    path = SplinePath(p.start_joints, p.goal_joints, 10)
    u = np.linspace(0.0, 1.0, 161)
    bounded = SteerProblem(p, path, u, active_m=0.08)
    full = SteerProblem(p, path, u, active_m=0.08)
    rng = np.random.default_rng(1)
    X = path.straight() + rng.normal(0.0, 0.05, (path.K, p.chaser.n_joints))
    bounded.clearance.reset()
    for it in range(12):
        Xt = X + rng.normal(0.0, 0.003 * 4 ** (it % 3), X.shape)
        a = bounded.evaluate(Xt).prox
        full.clearance.reset()  # every pair at every sample
        b = full.evaluate(Xt).prox
        assert np.array_equal(a.sample, b.sample) and np.array_equal(a.pair, b.pair)
        assert np.allclose(a.distance, b.distance, rtol=0.0, atol=1e-7)
        assert np.allclose(a.normal, b.normal, rtol=0.0, atol=1e-5)
        close = b.min_per_sample < 0.08
        assert np.allclose(a.min_per_sample[close], b.min_per_sample[close], atol=1e-7)
        assert np.all(a.min_per_sample <= b.min_per_sample + 1e-7)
        if it % 3 == 2:
            X = Xt
    # the bounds left pairs out
    assert bounded.clearance.queries < 0.5 * full.clearance.queries
