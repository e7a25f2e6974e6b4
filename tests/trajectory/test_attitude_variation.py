"""The attitude variation of a joint path against central finite differences of its replay."""

from __future__ import annotations

import numpy as np
import pytest

from ffplan.optimize.attitude import attitude_variation, path_attitude
from ffplan.optimize.path import SplinePath
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import final_attitude
from ffplan.trajectory.attitude_residual import AttitudeResidual
from ffplan.trajectory.bump_correction import bumps

N = 801  # nodes: the trapezoid rule's error is O(Δu²)


def _case(chaser, seed):
    """A curved path across half the joint range, a start attitude and a goal 0.3 rad away."""
    rng = np.random.default_rng(seed)
    n = chaser.n_joints
    lo, hi = np.maximum(chaser.lower_limits, -3.0), np.minimum(chaser.upper_limits, 3.0)
    a, b = lo + (hi - lo) * rng.uniform(0.3, 0.4, n), lo + (hi - lo) * rng.uniform(0.6, 0.7, n)
    u = np.linspace(0.0, 1.0, N)
    theta = a + np.outer(u, b - a) + np.outer(np.sin(np.pi * u), rng.normal(0.0, 0.3, n))
    kind = chaser.kind
    start = kind.coords(kind.exp(rng.normal(0.0, 0.2, kind.tangent_dim)))
    kin = BatchKinematics(chaser.model, kind)
    end = final_attitude(kin, theta[None], kind.element(start))
    goal = kind.coords(kind.compose(np.asarray(end).reshape(kind.element(start).shape),
                                    kind.exp(np.full(kind.tangent_dim, 0.3 / np.sqrt(
                                        kind.tangent_dim)))))
    return kin, u, theta, start, goal, rng


@pytest.mark.parametrize(("name", "seed"), [("planar", 0), ("planar", 1), ("ur5", 0),
                                            ("ur5", 1)])
def test_the_final_variation_is_the_derivative_of_the_replayed_residual(name, seed, request):
    """AttitudeResidual.jacobian (exact arrival) against (r(θ + εΦc) − r(θ − εΦc)) / 2ε."""
    chaser = request.getfixturevalue(name)
    kin, u, theta, start, goal, rng = _case(chaser, seed)
    res = AttitudeResidual(kin, start, goal)
    phi, dphi = bumps(u, 5)
    r = res(theta[None])[0]
    assert np.linalg.norm(r) > 0.2  # away from the goal: the log map's differential matters
    G = res.jacobian(theta, u, phi, dphi, r)
    assert G.shape == (chaser.kind.tangent_dim, 5, chaser.n_joints)
    for _ in range(3):
        c = rng.normal(0.0, 1.0, (5, chaser.n_joints))
        eps = 1e-5
        fd = (res((theta + eps * phi @ c)[None])[0] - res((theta - eps * phi @ c)[None])[0]) \
            / (2 * eps)
        lin = np.einsum("akj,kj->a", G, c)
        assert np.linalg.norm(fd) > 1e-3
        assert np.linalg.norm(lin - fd) < 1e-4 * np.linalg.norm(fd)


@pytest.mark.parametrize("name", ["planar", "ur5"])
def test_the_optimisers_variation_ends_where_the_final_variation_does(name, request):
    """attitude_variation's last sample (Simpson, world frame) through the kind's residual is
    the final variation (trapezoid, body frame) and both are the finite difference."""
    chaser = request.getfixturevalue(name)
    kind = chaser.kind
    kin, _, _, start, goal, rng = _case(chaser, 2)
    path = SplinePath(np.zeros(chaser.n_joints), 0.5 * np.ones(chaser.n_joints), 6)
    X = path.straight() + rng.normal(0.0, 0.3, (path.K, chaser.n_joints))
    u = np.linspace(0.0, 1.0, N)
    node, mid = path.sample(u), path.sample(0.5 * (u[1:] + u[:-1]))
    theta = node.theta(X)
    pa = path_attitude(kind, kin, theta, kind.element(start))
    xi = attitude_variation(kind, kin, node, X, mid, pa.R)[-1]  # (d, K, n)
    res = AttitudeResidual(kin, start, goal)
    r = res(theta[None])[0]
    simpson = kind.residual_variation(r, pa.R[-1], xi)
    trapezoid = res.jacobian(theta, u, node.phi, node.dphi, r)
    dX = rng.normal(0.0, 1.0, X.shape)
    eps = 1e-5
    fd = (res(path.sample(u).theta(X + eps * dX)[None])[0]
          - res(path.sample(u).theta(X - eps * dX)[None])[0]) / (2 * eps)
    for G in (simpson, trapezoid):
        assert np.linalg.norm(np.einsum("akj,kj->a", G, dX) - fd) < 1e-4 * np.linalg.norm(fd)
    if kind.turn_axis is None:  # 3D: the world-frame ξ must be turned into the final frame
        unturned = kind.residual_variation(r, np.eye(3), xi)
        assert np.linalg.norm(np.einsum("akj,kj->a", unturned, dX) - fd) > 1e-2 * np.linalg.norm(fd)
