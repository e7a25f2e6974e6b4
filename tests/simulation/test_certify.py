"""The continuous clearance verdict: its motion bound, and collisions hidden between rows."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from ffplan.collision import CollisionOptions, CollisionScene, Obstacle
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.certify import MotionCertifier
from ffplan.simulation.motion_bound import MotionBound
from ffplan.simulation.replay import attitude_along, place_along, replay_joint_path


def _att0(chaser):
    """The identity attitude of the chaser's base kind."""
    return chaser.kind.identity()


def _corners(geom) -> np.ndarray:
    geom.computeLocalAABB()
    lo, hi = np.array(geom.aabb_local.min_), np.array(geom.aabb_local.max_)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                     for z in (lo[2], hi[2])])


def _body_points(chaser, q: np.ndarray) -> dict[int, np.ndarray]:
    """World positions of the AABB corners of every robot geometry, by body."""
    gm = chaser.collision_model
    data, gdata = chaser.model.createData(), gm.createData()
    pin.updateGeometryPlacements(chaser.model, data, gm, gdata, q)
    out: dict[int, list[np.ndarray]] = {}
    for k, go in enumerate(gm.geometryObjects):
        M = gdata.oMg[k]
        pts = (np.array(M.rotation) @ _corners(go.geometry).T).T + np.array(M.translation)
        out.setdefault(int(go.parentJoint) - 1, []).append(pts)
    return {b: np.vstack(p) for b, p in out.items()}


@pytest.mark.parametrize("name", ["planar", "ur5", "panda"])
def test_motion_bound_holds_along_random_motions(name, request):
    """Every geometry point moves no farther than the bound, integrating the attitude finely."""
    chaser = request.getfixturevalue(name)
    bound = MotionBound(chaser, chaser.collision_model)
    rng = np.random.default_rng(7)
    kin = BatchKinematics(chaser.model, chaser.kind)
    worst = 0.0
    for _ in range(12):
        lo, hi = np.maximum(chaser.lower_limits, -3.0), np.minimum(chaser.upper_limits, 3.0)
        a = rng.uniform(lo, hi)
        b = np.clip(a + rng.uniform(-0.4, 0.4, a.size), lo, hi)
        theta = a + np.linspace(0.0, 1.0, 201)[:, None] * (b - a)
        rep = place_along(chaser, kin, theta, attitude_along(kin, theta, _att0(chaser)),
                          np.zeros(3))
        p0 = _body_points(chaser, rep.q[0])
        limit = bound.body_motion((b - a)[None, :])[0]
        for qk in rep.q[1:]:
            for body, pts in _body_points(chaser, qk).items():
                moved = float(np.max(np.linalg.norm(pts - p0[body], axis=1)))
                assert moved <= limit[body] + 1e-9
                worst = max(worst, moved / limit[body])
    assert worst > 0.05  # the bound is not vacuous: it is within 20× of the real motion


def _scene(chaser, obstacles, margin=0.0, self_collision=False):
    return CollisionScene(chaser, obstacles, CollisionOptions(margin_m=margin,
                                                              self_collision=self_collision))


def _plate(centre: np.ndarray, normal: np.ndarray, side: float, thickness: float) -> Obstacle:
    """A thin box at centre whose thin side is along normal."""
    n = normal / np.linalg.norm(normal)
    R, _ = Rotation.align_vectors([n], [[0.0, 0.0, 1.0]])
    return Obstacle("box", np.asarray(centre, dtype=float), R.as_euler("ZYX"),
                    size=np.array([side, side, thickness]), name="plate")


def _dense_collides(scene: CollisionScene, chaser, theta: np.ndarray, per_segment: int) -> bool:
    """Independent check: dense rows (joints linear), attitude integrated on the dense rows."""
    t = np.linspace(0.0, 1.0, per_segment * (theta.shape[0] - 1) + 1)
    dense = np.array([np.interp(t, np.linspace(0.0, 1.0, theta.shape[0]), theta[:, j])
                      for j in range(theta.shape[1])]).T
    rep = replay_joint_path(chaser, dense, _att0(chaser), np.zeros(3))
    gm = scene.geometry_model.copy()
    data, gdata = chaser.model.createData(), gm.createData()
    for q in rep.q:
        pin.updateGeometryPlacements(chaser.model, data, gm, gdata, q)
        for pair in gm.collisionPairs:
            req = coal.DistanceRequest()
            res = coal.DistanceResult()
            coal.distance(gm.geometryObjects[pair.first].geometry, gdata.oMg[pair.first],
                          gm.geometryObjects[pair.second].geometry, gdata.oMg[pair.second],
                          req, res)
            if res.min_distance <= 0.0:
                return True
    return False


def test_thin_plates_between_rows_are_caught(ur5):
    """A plate across the path between two rows: the rows are clear, the motion is not."""
    rng = np.random.default_rng(3)
    kin = BatchKinematics(ur5.model, ur5.kind)
    caught = 0
    reach = np.array([0.037, -1.18, -1.318, -2.215, -1.571, 1.534])  # the tool held out
    for case in range(10):
        a = reach + rng.uniform(-0.5, 0.5, 6)
        b = a + rng.uniform(-0.6, 0.6, 6)
        theta = np.vstack([a, b])
        rep = replay_joint_path(ur5, theta, _att0(ur5), np.zeros(3))
        mid = a + rng.uniform(0.3, 0.7) * (b - a)
        rm = place_along(ur5, kin, np.vstack([a, mid]),
                         attitude_along(kin, np.vstack([a, mid]), _att0(ur5)), np.zeros(3))
        data = ur5.model.createData()
        ends = []
        for q in (rep.q[0], rm.q[1], rep.q[1]):
            pin.framesForwardKinematics(ur5.model, data, q)
            ends.append(np.array(data.oMf[ur5.ee_frame_id].translation))
        plate = _plate(ends[1], ends[2] - ends[0], 0.03, 0.001)
        scene = _scene(ur5, [plate])
        if bool(np.any(scene.collides(rep.q))):
            continue  # a row touches the plate: not a case hidden between rows
        dense = _dense_collides(scene, ur5, theta, 400)
        verdict = MotionCertifier(scene).certify(theta, rep.att, np.zeros(3))
        if dense:
            caught += 1
            assert not verdict.collision_free, f"case {case}: a dense check finds a collision"
            assert "plate" in verdict.reason
    assert caught >= 6  # most cases put the plate across a link's way


def test_a_clear_motion_is_proven(ur5):
    """Far from a plate the verdict proves the motion, with the minimum and where it occurs."""
    theta = np.vstack([np.zeros(6), np.full(6, 0.3)])
    rep = replay_joint_path(ur5, theta, _att0(ur5), np.zeros(3))
    scene = _scene(ur5, [_plate(np.array([5.0, 0.0, 0.0]), np.array([1.0, 0, 0]), 0.5, 0.01)],
                   margin=0.02)
    verdict = MotionCertifier(scene).certify(theta, rep.att, np.zeros(3), np.array([0.0, 2.0]))
    assert verdict.collision_free and verdict.reason == ""
    (m,) = verdict.obstacles
    assert m.name == "plate" and m.clearance_m == 0.02 and 3.0 < m.min_distance_m < 5.0
    assert 0.0 <= m.t_s <= 2.0


def test_margin_violation_inside_a_segment_is_reported(ur5):
    """A plate the rows keep > 5 mm from, but the middle of the motion comes within 2 mm of."""
    theta = np.vstack([np.zeros(6), np.r_[0.3, np.zeros(5)]])
    kin = BatchKinematics(ur5.model, ur5.kind)
    dense = np.linspace(0.0, 1.0, 201)[:, None] * theta[1]
    rep = place_along(ur5, kin, dense, attitude_along(kin, dense, _att0(ur5)), np.zeros(3))
    data = ur5.model.createData()
    pts = []
    for q in rep.q[[0, 100, 200]]:
        pin.framesForwardKinematics(ur5.model, data, q)
        pts.append(np.array(data.oMf[ur5.ee_frame_id].translation))
    normal = pts[1] - 0.5 * (pts[0] + pts[2])  # the arc bulges outwards from its chord
    normal /= np.linalg.norm(normal)
    centre = pts[1] + 0.1 * normal
    for _ in range(3):  # slide the plate until the motion's closest approach is 2 mm
        scene = _scene(ur5, [_plate(centre, normal, 0.3, 0.001)])
        closest = min(scene.min_distance(q) for q in rep.q)
        centre = centre - (closest - 0.002) * normal
    scene = _scene(ur5, [_plate(centre, normal, 0.3, 0.001)], margin=0.005)
    assert min(scene.min_distance(q) for q in rep.q) < 0.0025
    rows = replay_joint_path(ur5, theta, _att0(ur5), np.zeros(3))
    assert min(scene.min_distance(q) for q in rows.q) > 0.005  # the rows alone would pass
    assert not bool(np.any(scene.collides(rows.q, with_margin=True)))
    verdict = MotionCertifier(scene).certify(theta, rows.att, np.zeros(3))
    assert not verdict.collision_free
    assert "(its clearance: 0.005 m)" in verdict.reason


def test_link_through_a_disc_axis_is_a_collision(ur5):
    """The coal false negative of the collide path: a link through a thin disc's axis."""
    theta = np.array([0.3, -1.2, 1.0, -1.4, -1.5, 0.2])
    q = ur5.kind.layout.configuration(ur5.model, theta, _att0(ur5), np.zeros(3))
    data = ur5.model.createData()
    pin.forwardKinematics(ur5.model, data, q)
    elbow, wrist = np.array(data.oMi[4].translation), np.array(data.oMi[5].translation)
    axis = (wrist - elbow) / np.linalg.norm(wrist - elbow)
    R, _ = Rotation.align_vectors([axis], [[0.0, 0.0, 1.0]])
    disc = Obstacle("cylinder", 0.5 * (elbow + wrist), R.as_euler("ZYX"), radius=0.25,
                    length=0.01, name="disc")
    scene = _scene(ur5, [disc])
    rows = replay_joint_path(ur5, np.vstack([theta, theta]), _att0(ur5), np.zeros(3))
    verdict = MotionCertifier(scene).certify(rows.q[:, 7:], rows.att, np.zeros(3))
    assert not verdict.collision_free
    assert "forearm_link–disc collides" in verdict.reason


def test_pair_margins(ur5):
    """Obstacle pairs take the obstacle's own clearance or the planner's; self pairs theirs."""
    far = Obstacle("sphere", np.array([3.0, 0, 0]), np.zeros(3), radius=0.1, name="panel")
    fixture = Obstacle("sphere", np.array([-3.0, 0, 0]), np.zeros(3), radius=0.1,
                       name="fixture", clearance_m=0.002)
    scene = CollisionScene(ur5, [far, fixture], CollisionOptions(
        margin_m=0.03, self_margin_m=0.004, self_collision=True))
    owner = scene.pair_obstacle
    assert np.all(scene.pair_margins[owner == 0] == 0.03)
    assert np.all(scene.pair_margins[owner == 1] == 0.002)
    assert np.all(scene.pair_margins[owner < 0] == 0.004) and np.any(owner < 0)


def _same_verdict(scene, theta, att, t):
    """The pruned verdict against the reference that computes every pair everywhere."""
    full = MotionCertifier(scene, prune=False).certify(theta, att, np.zeros(3), t)
    pruned = MotionCertifier(scene).certify(theta, att, np.zeros(3), t)
    assert pruned.collision_free == full.collision_free
    assert pruned.reason == full.reason
    np.testing.assert_array_equal(pruned.failed_segments, full.failed_segments)
    assert [o.to_json() for o in pruned.obstacles] == [o.to_json() for o in full.obstacles]
    assert (pruned.self_pairs is None) == (full.self_pairs is None)
    if full.self_pairs is not None:
        assert pruned.self_pairs.to_json() == full.self_pairs.to_json()
    return full, pruned


@pytest.mark.parametrize("name", ["panda_stowed_reach", "ur5_stuck_panel",
                                  "xarm7_thruster_pod"])
def test_pruned_pairs_give_the_verdict_and_minima_of_every_pair_everywhere(name):
    """Computing a pair only near its clearance or its group's minimum changes nothing the
    verdict reports (clear motions, motions that violate a clearance, self pairs)."""
    from tests.optimize.conftest import SCENARIOS

    from ffplan.scenario import load_scenario
    from ffplan.scenario.problem import load_problem

    p = load_problem(load_scenario(SCENARIOS / "suite" / f"{name}.toml"), n_threads=1)
    rng = np.random.default_rng(7)
    kin = BatchKinematics(p.chaser.model, p.chaser.kind)
    assert MotionCertifier(p.scene).prune  # a 3D scene has enough pairs to be pruned
    outcomes = set()
    for case in range(4):
        a = p.start_joints if case == 0 else p.start_joints + rng.uniform(-0.4, 0.4,
                                                                          p.start_joints.size)
        b = p.goal_joints + (0.0 if case == 0 else rng.uniform(-0.4, 0.4, a.size))
        theta = np.clip(np.linspace(a, b, 120), p.chaser.lower_limits, p.chaser.upper_limits)
        theta += 0.05 * np.sin(np.linspace(0.0, 6.0, 120))[:, None]  # not a straight line
        att = attitude_along(kin, theta, p.chaser.kind.element(p.start_att))
        full, pruned = _same_verdict(p.scene, theta, att, np.linspace(0.0, 10.0, 120))
        outcomes.add(full.collision_free)
    if name == "ur5_stuck_panel":  # paths past the stuck panel: clear and violating ones
        assert outcomes == {True, False}
