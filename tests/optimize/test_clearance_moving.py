"""The optimiser's clearance rows against obstacles that move with the target."""

from __future__ import annotations

import numpy as np
import pytest
from tests.collision.moving_scenes import T_END, UR5_REACH, sweep

from ffplan.collision.distance import PairDistances
from ffplan.optimize.clearance import ClearanceModel
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import replay_joint_path

STEP = np.array([0.05, -0.04, 0.03, 0.0, 0.02, 0.1])


def _samples(ur5, kin, shift: float, n: int = 30):
    """Configurations along a short arm motion, and the bodies' world placements there."""
    theta = UR5_REACH + np.linspace(0.0, 1.0, n)[:, None] * (1.0 + shift) * STEP
    rep = replay_joint_path(ur5, theta, ur5.kind.identity(), np.zeros(3))
    R = ur5.kind.matrix(rep.att)
    Rj, pj = kin.joint_frames(theta)
    frames = (np.einsum("nab,njbc->njac", R, Rj),
              rep.base_position[:, None, :] + np.einsum("nab,njb->nja", R, pj))
    return rep.q, frames


def test_rows_are_taken_at_their_times_with_the_witness_velocity(ur5):
    """Each row's distance is the pair's at (q, t); it carries t; the velocity of the knob's
    witness point is that of a point fixed in the target, and nᵀ·v_b is the distance's rate
    with the joints held (central differences)."""
    sw = sweep(ur5, UR5_REACH, "forearm_link_0", (0.0, 0.0, 0.1), 0.03)
    scene = sw.scene
    kin = BatchKinematics(ur5.model, ur5.kind)
    model = ClearanceModel(scene, kin)
    q, frames = _samples(ur5, kin, 0.0)
    t = np.linspace(0.0, T_END, q.shape[0])
    prox = model.proximity(q, 0.3, frames, times=t)
    on = scene.moving.pair_moving[prox.pair]
    assert on.sum() >= 10 and (~on).sum() >= 1  # knob rows and self rows
    np.testing.assert_array_equal(prox.time, t[prox.sample])
    assert np.all(prox.velocity_b[~on] == 0.0)
    pd = PairDistances(ur5.model, scene.geometry_model, scene.moving)
    h = 1e-4
    motion = scene.moving.motion
    for r in np.flatnonzero(on).tolist():
        i, k, tr = int(prox.sample[r]), np.array([prox.pair[r]]), float(prox.time[r])
        assert pd.at(q[i], k, tr)[0] == pytest.approx(prox.distance[r], abs=1e-7)
        # the witness point, fixed in the target at tr, moved to tr ± h
        p, R = motion.pose(np.array([tr - h, tr, tr + h]))
        body = R[1].T @ (prox.point_b[r] - p[1])
        fd = (p[2] + R[2] @ body - p[0] - R[0] @ body) / (2.0 * h)
        assert np.allclose(prox.velocity_b[r], fd, atol=1e-9)
        rate = (pd.at(q[i], k, tr + h)[0] - pd.at(q[i], k, max(tr - h, 0.0))[0]) \
            / (tr + h - max(tr - h, 0.0))
        assert prox.normal[r] @ prox.velocity_b[r] == pytest.approx(rate, abs=1e-5)


def test_bounded_rows_equal_every_pair_when_the_times_change(ur5):
    """Along calls whose configurations and times both change (a capture time that moves),
    the bounded rows are those of computing every pair; the references are kept."""
    sw = sweep(ur5, UR5_REACH, "forearm_link_0", (0.0, 0.0, 0.1), 0.03)
    kin = BatchKinematics(ur5.model, ur5.kind)
    bounded, full = ClearanceModel(sw.scene, kin), ClearanceModel(sw.scene, kin)
    for it in range(8):
        q, frames = _samples(ur5, kin, 0.02 * it)
        t = np.linspace(0.0, T_END + 0.4 * it, q.shape[0])
        a = bounded.proximity(q, 0.12, frames, times=t)
        full.reset()
        b = full.proximity(q, 0.12, frames, times=t)
        assert b.sample.size > 0
        np.testing.assert_array_equal(a.sample, b.sample)
        np.testing.assert_array_equal(a.pair, b.pair)
        assert np.allclose(a.distance, b.distance, rtol=0.0, atol=1e-7)
        np.testing.assert_array_equal(a.time, b.time)
        assert np.allclose(a.velocity_b, b.velocity_b, rtol=0.0, atol=1e-6)
        close = b.min_per_sample < 0.12
        assert np.allclose(a.min_per_sample[close], b.min_per_sample[close], atol=1e-7)
        assert np.all(a.min_per_sample <= b.min_per_sample + 1e-7)
    assert bounded.queries < 0.6 * full.queries  # the bounds left pairs out


def test_the_times_are_required(ur5):
    sw = sweep(ur5, UR5_REACH, "forearm_link_0", (0.0, 0.0, 0.1), 0.03)
    kin = BatchKinematics(ur5.model, ur5.kind)
    q, frames = _samples(ur5, kin, 0.0)
    with pytest.raises(ValueError, match="need the times"):
        ClearanceModel(sw.scene, kin).proximity(q, 0.1, frames)
    still = ClearanceModel(sw.scene.at(3.0), kin).proximity(q, 0.1, frames)
    assert still.time is None and still.velocity_b is None
