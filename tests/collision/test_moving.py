"""Obstacles on a moving target: where they are at t, and how fast their points can move."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation
from tests.collision.moving_scenes import PLANAR_BENT, T_END, T_PASS, UR5_REACH, sweep

from ffplan.collision import CollisionScene, Obstacle
from ffplan.collision.distance import PairDistances
from ffplan.collision.moving import SPEED_SLACK, MovingObstacles
from ffplan.target import TargetMotion


def _cases(request):
    """(chaser, held joints, link, offset of S, knob radius) for the UR5 and the planar arm."""
    if request.param == "ur5":
        return request.getfixturevalue("ur5"), UR5_REACH, "forearm_link_0", (0.0, 0.0, 0.0), 0.03
    return request.getfixturevalue("planar"), PLANAR_BENT, "link_2_0", (0.0, 0.3, 0.0), 0.05


@pytest.fixture(params=["ur5", "planar"])
def case(request):
    return _cases(request)


def test_distances_at_t_are_those_of_the_still_scene_at_t(case):
    """PairDistances at (q, t) equal a still scene's with the knob fixed at its pose at t
    (scene.at(t)), for all pairs, a subset (at) and a mask (some); and the knob does move."""
    chaser, theta, link, offset, radius = case
    still = Obstacle("box", np.array([0.0, -1.5, 0.0]), np.zeros(3), size=np.full(3, 0.2),
                     name="wall")
    sw = sweep(chaser, theta, link, offset, radius, still=[still])
    scene, q = sw.scene, sw.rows.q[0]
    moving = PairDistances(chaser.model, scene.geometry_model, scene.moving)
    times = np.linspace(0.0, T_END, 9)
    D = moving(np.repeat(q[None, :], times.size, axis=0), times)
    rng = np.random.default_rng(4)
    for i, t in enumerate(times):
        snap = scene.at(float(t))
        assert snap.moving is None and not any(ob.on_target for ob in snap.obstacles)
        ref = PairDistances(chaser.model, snap.geometry_model)(q)[0]
        assert np.allclose(D[i], ref, rtol=0.0, atol=1e-12)
        ks = np.flatnonzero(rng.random(ref.size) < 0.5)
        assert np.allclose(moving.at(q, ks, float(t)), ref[ks], rtol=0.0, atol=1e-12)
    mask = rng.random(D.shape) < 0.5
    some = moving.some(np.repeat(q[None, :], times.size, axis=0), mask, np.full(D.shape, 9.0),
                       times)
    assert np.allclose(np.where(mask, D, 9.0), some, rtol=0.0, atol=1e-12)
    knob = scene.pair_obstacle == 0
    assert np.ptp(D[:, knob].min(axis=1)) > 0.1  # the knob sweeps past the arm
    wall = scene.pair_obstacle == 1
    assert np.ptp(D[:, wall], axis=0).max() == 0.0  # the wall stays put
    assert np.array_equal(scene.moving.pair_moving, knob)


def test_the_scene_holds_the_target_obstacles_at_t0(case):
    """The scene's own geometry and pools are the still scene at t = 0."""
    chaser, theta, link, offset, radius = case
    sw = sweep(chaser, theta, link, offset, radius)
    snap = sw.scene.at(0.0)
    q = sw.rows.q[0]
    ours = [d for _, _, d, _, _ in sw.scene.pair_distances(q)]
    theirs = [d for _, _, d, _, _ in snap.pair_distances(q)]
    assert np.allclose(ours, theirs, rtol=0.0, atol=1e-12)
    qs = np.array([q])
    assert sw.scene.collides(qs, with_margin=True) == snap.collides(qs, with_margin=True)


def test_times_are_required_where_obstacles_move(ur5):
    """No time, or not one per configuration: refused; an obstacle on no target: refused."""
    sw = sweep(ur5, UR5_REACH, "forearm_link_0", (0.0, 0.0, 0.0), 0.03)
    pd = PairDistances(ur5.model, sw.scene.geometry_model, sw.scene.moving)
    with pytest.raises(ValueError, match="need the times"):
        pd(sw.rows.q)
    with pytest.raises(ValueError, match="one time per configuration"):
        pd(sw.rows.q, np.zeros(3))
    with pytest.raises(ValueError, match="on the target"):
        CollisionScene(ur5, sw.scene.obstacles)
    # a still scene takes times and ignores them
    still = PairDistances(ur5.model, sw.scene.at(T_PASS).geometry_model)
    assert np.array_equal(still(sw.rows.q, np.array([0.0, 5.0])), still(sw.rows.q))


def _body_points(moving: MovingObstacles, gm: pin.GeometryModel) -> np.ndarray:
    """Corners of the moving obstacles' bounding boxes, in the target's body frame."""
    out = []
    for g, M in zip(moving.geometry_ids.tolist(), moving.placements_body, strict=True):
        geom = gm.geometryObjects[g].geometry
        geom.computeLocalAABB()
        lo, hi = np.asarray(geom.aabb_local.min_), np.asarray(geom.aabb_local.max_)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        out.append(np.array([M.act(c) for c in corners]))
    return np.vstack(out)


def _panels(ur5, motion: TargetMotion) -> CollisionScene:
    """Two panels and a post on the target, one fixed box."""
    on = {"on_target": True}
    obstacles = [
        Obstacle("box", np.array([0.4, 0.1, -0.2]), np.array([0.3, 0.2, 0.1]),
                 size=np.array([0.6, 0.4, 0.02]), name="panel", **on),
        Obstacle("cylinder", np.array([-0.2, 0.5, 0.3]), np.array([0.0, 1.0, 0.0]),
                 radius=0.05, length=0.5, name="post", **on),
        Obstacle("box", np.array([2.0, 0.0, 0.0]), np.zeros(3), size=np.full(3, 0.1)),
    ]
    return CollisionScene(ur5, obstacles, target=motion)


TUMBLE = TargetMotion(np.array([1.5, 0.2, 0.3]), np.eye(3), np.array([0.05, 0.3, 0.12]),
                      inertia=np.diag([10.0, 14.0, 20.0]), v=np.array([0.01, -0.02, 0.0]))
SPIN = TargetMotion(np.array([1.5, 0.2, 0.3]), np.eye(3), np.array([0.0, 0.04, 0.07]),
                    v=np.array([0.0, 0.0, 0.03]))


@pytest.mark.parametrize("motion", [SPIN, TUMBLE], ids=["spin", "tumble"])
def test_no_point_moves_faster_than_the_speed_bound(ur5, motion):
    """Finite differences of the obstacles' points, as the scene places them, over 120 s at
    1 ms: never above speed_bound_m_s, and within 30 % of it (the bound is not vacuous)."""
    scene = _panels(ur5, motion)
    moving = scene.moving
    assert moving is not None and moving.geometry_ids.size == 2
    pts = _body_points(moving, scene.geometry_model)
    dt = 1e-3
    fastest = 0.0
    for start in np.arange(0.0, 120.0, 10.0):
        t = start + dt * np.arange(10_001)
        p, R = motion.pose(t)
        x = p[:, None, :] + np.einsum("tij,kj->tki", R, pts)
        fastest = max(fastest, float(np.max(np.linalg.norm(np.diff(x, axis=0), axis=2))) / dt)
    # the scene places its geometry by the same poses
    t0 = 37.25
    placed = moving.world_placements(t0)
    p, R = motion.pose(t0)
    for M, Mb in zip(placed, moving.placements_body, strict=True):
        assert np.allclose(M.translation, p[0] + R[0] @ Mb.translation, atol=1e-13)
    assert fastest <= moving.speed_bound_m_s
    assert fastest > 0.7 * moving.speed_bound_m_s
    if motion.inertia is not None:  # a tumble: |ω| varies, the bound holds its largest
        w = np.linalg.norm(motion.twist(np.linspace(0.0, 120.0, 2001))[1], axis=1)
        assert np.ptp(w) > 0.01 * w.max()
        assert w.max() <= moving.omega_max_rad_s


def test_the_integrated_tumble_keeps_what_the_bound_assumes():
    """The bound takes |ω| ≤ √(2E/I_min) of the exact motion; the integrated attitude keeps E
    (2.9e-13 relative over 120 s, measured) and turns at |ω_b| (7.4e-11 relative, finite
    differences over 0.1 ms): far inside SPEED_SLACK (1e-6)."""
    t = np.arange(0.0, 120.0, 0.37)
    h = 1e-4
    R0, R1 = TUMBLE.pose(t)[1], TUMBLE.pose(t + h)[1]
    turn = Rotation.from_matrix(np.einsum("tji,tjk->tik", R0, R1)).as_rotvec()
    w = np.linalg.norm(TUMBLE.body_rate(t + 0.5 * h), axis=1)
    assert np.max(np.abs(np.linalg.norm(turn, axis=1) / h - w) / w) < 1e-3 * SPEED_SLACK
    wb = TUMBLE.body_rate(t)
    energy = np.einsum("ti,ij,tj->t", wb, TUMBLE.inertia, wb)
    assert np.max(np.abs(energy - energy[0])) < 1e-3 * SPEED_SLACK * energy[0]


def test_the_speed_bound_counts_the_prism_of_a_cylinder(ur5):
    """A cylinder's radius about the CoM is taken on its circumscribed prism (the distance
    queries' shape), which reaches farther than the cylinder: the half diagonal of the
    prism's bounding box, √2·r / cos(π/24) across a short cylinder."""
    post = Obstacle("cylinder", np.zeros(3), np.zeros(3), radius=0.1, length=0.0001,
                    on_target=True)
    scene = CollisionScene(ur5, [post], target=SPIN)
    assert scene.moving is not None
    assert scene.moving.radius_m == pytest.approx(np.sqrt(2.0) * 0.1 / np.cos(np.pi / 24), abs=1e-4)
