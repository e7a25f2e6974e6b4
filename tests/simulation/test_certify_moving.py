"""The continuous verdict against obstacles that move with the target (space-time)."""

from __future__ import annotations

import numpy as np
import pytest
from tests.collision.moving_scenes import PLANAR_BENT, T_END, T_PASS, UR5_REACH, sweep

from ffplan.collision.distance import PairDistances
from ffplan.simulation.certify import MotionCertifier
from ffplan.simulation.replay import replay_joint_path

#: (chaser fixture, held joints, link swept past, offset of the pass point for a hit and for a
#: miss, knob radius)
CASES = {"ur5": ("ur5", UR5_REACH, "forearm_link_0", (0.0, 0.0, 0.0), (0.0, 0.0, 0.25), 0.03),
         "planar": ("planar", PLANAR_BENT, "link_2_0", (0.0, 0.3, 0.0), (0.3, 0.0, 0.0), 0.05)}


def _dense_knob_distance(sw, n: int = 2001) -> tuple[float, float]:
    """Independent check: the knob's smallest distance to the still arm at n times, and when."""
    scene = sw.scene
    pd = PairDistances(scene.chaser.model, scene.geometry_model, scene.moving)
    t = np.linspace(0.0, T_END, n)
    D = pd(np.repeat(sw.rows.q[:1], n, axis=0), t)[:, scene.pair_obstacle == 0].min(axis=1)
    return float(D.min()), float(t[np.argmin(D)])


def _row_knob_distances(sw) -> np.ndarray:
    scene = sw.scene
    pd = PairDistances(scene.chaser.model, scene.geometry_model, scene.moving)
    return pd(sw.rows.q, np.array([0.0, T_END]))[:, scene.pair_obstacle == 0]


@pytest.mark.parametrize("name", CASES)
def test_a_knob_sweeping_through_a_still_link_between_clear_rows_is_refused(name, request):
    """The arm is held still; the knob is clear of it at both rows (the rows alone would
    pass) and passes through a link between them: refused, at the pass."""
    fixture, theta, link, hit, _, radius = CASES[name]
    sw = sweep(request.getfixturevalue(fixture), theta, link, hit, radius)
    rows = _row_knob_distances(sw)
    assert rows.min() > sw.scene.pair_margins.max() + 0.1  # both rows are clear
    dense, when = _dense_knob_distance(sw)
    assert dense < 0.0 and abs(when - T_PASS) < 1.0  # the motion collides, near the pass
    verdict = MotionCertifier(sw.scene).certify(sw.theta, sw.rows.att, np.zeros(3),
                                                np.array([0.0, T_END]))
    assert not verdict.collision_free
    assert "knob" in verdict.reason and list(verdict.failed_segments) == [0]
    knob = next(o for o in verdict.obstacles if o.name == "knob")
    assert knob.min_distance_m < 0.0 and 0.0 < knob.t_s < T_END


@pytest.mark.parametrize("name", CASES)
def test_a_knob_that_misses_the_arm_is_proven_clear(name, request):
    """The same sweep shifted off the arm: proven, by bisection (the rows' distances do not
    cover the knob's travel between them), and a dense check agrees."""
    fixture, theta, link, _, miss, radius = CASES[name]
    sw = sweep(request.getfixturevalue(fixture), theta, link, miss, radius)
    dense, _ = _dense_knob_distance(sw)
    assert dense > sw.scene.pair_margins.max()
    rows = _row_knob_distances(sw)
    travel = sw.scene.moving.speed_bound_m_s * T_END
    assert rows[0].min() + rows[1].min() < travel  # the rows alone prove nothing
    verdict = MotionCertifier(sw.scene).certify(sw.theta, sw.rows.att, np.zeros(3),
                                                np.array([0.0, T_END]))
    assert verdict.collision_free, verdict.reason
    assert verdict.evaluations > 2  # configurations between the rows were evaluated
    knob = next(o for o in verdict.obstacles if o.name == "knob")
    assert knob.min_distance_m >= dense - 1e-9  # a minimum over fewer instants


def test_the_times_are_required(ur5):
    sw = sweep(ur5, UR5_REACH, "forearm_link_0", (0.0, 0.0, 0.25), 0.03)
    certifier = MotionCertifier(sw.scene)
    with pytest.raises(ValueError, match="times of the 2 rows"):
        certifier.certify(sw.theta, sw.rows.att, np.zeros(3))
    with pytest.raises(ValueError, match="times of the 2 rows"):
        certifier.certify(sw.theta, sw.rows.att, np.zeros(3), np.zeros(3))


def test_a_moving_arm_and_a_moving_knob_pruned_as_computed_everywhere(ur5):
    """The arm moves through 40 rows while the knob sweeps: the pruned verdict (bounds that
    add the knob's travel) reports what computing every pair everywhere does, for a clear
    sweep and for one that hits; the hit is where a dense check finds it."""
    for offset, clear in (((0.0, 0.0, 0.25), True), ((0.0, 0.0, 0.0), False)):
        sw = sweep(ur5, UR5_REACH, "forearm_link_0", offset, 0.03)
        theta = UR5_REACH + np.linspace(0.0, 1.0, 40)[:, None] * np.array(
            [0.05, -0.04, 0.03, 0.0, 0.02, 0.1])
        t = np.linspace(0.0, T_END, 40)
        att = replay_joint_path(ur5, theta, ur5.kind.identity(), np.zeros(3)).att
        full = MotionCertifier(sw.scene, prune=False).certify(theta, att, np.zeros(3), t)
        pruned = MotionCertifier(sw.scene).certify(theta, att, np.zeros(3), t)
        assert MotionCertifier(sw.scene).prune
        assert pruned.collision_free == full.collision_free == clear
        assert pruned.reason == full.reason
        np.testing.assert_array_equal(pruned.failed_segments, full.failed_segments)
        for a, b in zip(pruned.obstacles, full.obstacles, strict=True):
            assert a.pair == b.pair and a.t_s == b.t_s
            assert a.min_distance_m == pytest.approx(b.min_distance_m, abs=1e-12)
        assert pruned.evaluations <= full.evaluations
        # dense rows: joints and times linear between the rows, the knob at each time
        dense_t = np.linspace(0.0, T_END, 40 * 50)
        dense = np.array([np.interp(dense_t, t, theta[:, j]) for j in range(6)]).T
        rep = replay_joint_path(ur5, dense, ur5.kind.identity(), np.zeros(3))
        pd = PairDistances(ur5.model, sw.scene.geometry_model, sw.scene.moving)
        D = pd(rep.q, dense_t)[:, sw.scene.pair_obstacle == 0]
        assert (D.min() > sw.scene.pair_margins.max()) == clear
        if not clear:  # every segment with a dense violation failed
            seg = np.minimum((dense_t / (T_END / 39)).astype(int), 38)
            hit = set(seg[np.any(D < sw.scene.pair_margins.max(), axis=1)].tolist())
            assert hit and hit <= set(full.failed_segments.tolist())
