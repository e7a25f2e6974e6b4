"""The optimiser's constraint Jacobians against central finite differences of the real thing."""

from __future__ import annotations

import numpy as np
import pytest
from tests.optimize.conftest import with_gap

from ffplan.optimize.path import SplinePath
from ffplan.optimize.problem import SteerProblem


@pytest.fixture(scope="module")
def ur5_problem():
    _, p = with_gap("ur5_capture", 3.0, (1.0, 0.0, 1.0))
    path = SplinePath(p.start_joints, p.goal_joints, 10)
    # a fine sample grid: the variation is integrated with Simpson's rule, the replay by RK4
    sp = SteerProblem(p, path, np.linspace(0, 1, 401),
                      active_m=0.3)
    X = path.straight() + np.random.default_rng(1).normal(0.0, 0.05, (path.K, p.chaser.n_joints))
    return sp, X


def _directional(sp, X, dX, h=1e-5):
    return sp.evaluate(X + h * dX), sp.evaluate(X - h * dX), h


def test_attitude_jacobian_matches_finite_differences(ur5_problem):
    sp, X = ur5_problem
    ev = sp.evaluate(X, proximity=False)
    J_att, J_ee, _ = sp.linearise(ev)
    rng = np.random.default_rng(2)
    for _ in range(3):
        dX = rng.normal(0.0, 1.0, X.shape)
        ep, em, h = _directional(sp, X, dX)
        fd = (ep.r_att - em.r_att) / (2 * h)
        assert np.allclose(J_att @ dX.reshape(-1), fd, rtol=0, atol=2e-4 * np.abs(fd).max())
        fd_ee = (ep.r_ee - em.r_ee) / (2 * h)
        assert np.allclose(J_ee @ dX.reshape(-1), fd_ee, atol=1e-7 * max(1.0, np.abs(fd_ee).max()))


def test_clearance_gradients_match_finite_differences(ur5_problem):
    """Link–obstacle rows (boxes against convex hulls): the witness-point gradient."""
    sp, X = ur5_problem
    ev = sp.evaluate(X)
    _, _, J_d = sp.linearise(ev)
    obstacle_rows = np.flatnonzero(sp.clearance.obstacle_pair[ev.prox.pair])
    assert obstacle_rows.size > 50
    rng = np.random.default_rng(3)
    dX = rng.normal(0.0, 1.0, X.shape)
    ep, em, h = _directional(sp, X, dX)

    def table(e):
        return {(i, k): d for i, k, d in zip(e.prox.sample, e.prox.pair, e.prox.distance,
                                             strict=True)}

    tp, tm = table(ep), table(em)
    pred = J_d @ dX.reshape(-1)
    errs, scale = [], []
    for r in obstacle_rows:
        key = (ev.prox.sample[r], ev.prox.pair[r])
        if key in tp and key in tm:
            fd = (tp[key] - tm[key]) / (2 * h)
            errs.append(abs(pred[r] - fd))
            scale.append(abs(fd))
    errs, scale = np.array(errs), np.array(scale)
    # smooth rows agree closely; a few rows sit where the closest features switch
    assert np.median(errs / (scale + 1e-3)) < 2e-3
    assert np.mean(errs < 0.02 * scale + 1e-4) > 0.95
