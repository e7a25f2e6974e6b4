"""The paper's point test (Algorithm 3) against coal on the planar 2-DoF chaser.

The point test samples h_RRT points on each link's axis (the segment joint → next joint, the
last one ending at the end effector) and asks whether one lies inside a box; coal checks the
link cylinders (radius r = 1 cm) exactly. What must hold, for random configurations placed
around a box (random base pose and box orientation):

* a sample inside the box is a point of the cylinder's axis inside it, so the point test never
  reports a collision coal does not see;
* the points are s = L / h_RRT apart, so the point test sees every axis chord through the box
  longer than s; a contact it misses is a cut between two samples, which (box sides ≥ s) pokes
  at most s/2 into the cylinder's axis: coal's penetration is then at most s/2 + r;
* doubling h_RRT keeps every sample (j/h = 2j/2h), so the detections only grow and the misses
  shrink towards the contacts that do not reach the axis (coal distance in (−r, 0)).

The axis chords are computed here from the URDF's joint offsets and angle sums, independently
of the package's kinematics, so a point test using a wrong frame or a wrong link fails.
"""

from __future__ import annotations

import numpy as np
import pytest

from ffplan.collision import CollisionOptions, CollisionScene, Obstacle
from ffplan.collision.obstacles import PLANAR_PRISM_HEIGHT
from ffplan.robot.chaser import ChaserModel

H_LEVELS = (6, 12, 24, 48, 96)  # nested samples; 6 puts the points one box side (0.1 m) apart
# (size x, size y, yaw): squares and rectangles, axis-aligned and turned
BOXES = ((0.1, 0.1, 0.0), (0.1, 0.1, 0.6), (0.1, 0.25, -1.1), (0.3, 0.12, 2.0))
BOX_CENTER = np.array([1.0, 0.3, 0.0])
N_CONFIGS = 3000  # per box


def _box(size_x: float, size_y: float, yaw: float) -> Obstacle:
    return Obstacle("box", BOX_CENTER.copy(), np.array([yaw, 0.0, 0.0]),
                    size=np.array([size_x, size_y, 1.0]), name="box",
                    prism_height_m=PLANAR_PRISM_HEIGHT)


def _geometry(chaser: ChaserModel) -> tuple[np.ndarray, float, np.ndarray, float]:
    """Joint-1 offset in the base, link length, end-effector offset, link radius (URDF)."""
    model = chaser.model
    j1 = np.array(model.jointPlacements[2].translation[:2])
    link = float(model.jointPlacements[3].translation[0])
    ee = np.array(model.frames[chaser.ee_frame_id].placement.translation[:2])
    assert np.allclose(model.jointPlacements[3].translation[1:], 0.0)
    assert np.allclose(ee, [link, 0.0])  # both links are the same length
    radii = {go.geometry.radius for go in chaser.collision_model.geometryObjects
             if go.parentJoint >= 2}
    assert len(radii) == 1
    return j1, link, ee, float(radii.pop())


def _chain(psi: np.ndarray, theta: np.ndarray, p: np.ndarray, j1: np.ndarray, link: float
           ) -> np.ndarray:
    """(B, 3, 2) positions of joint 1, joint 2 and the end effector (planar forward kinematics)."""
    c, s = np.cos(psi), np.sin(psi)
    r_j1 = p + np.stack([c * j1[0] - s * j1[1], s * j1[0] + c * j1[1]], axis=1)
    a1, a2 = psi + theta[:, 0], psi + theta[:, 0] + theta[:, 1]
    r_j2 = r_j1 + link * np.stack([np.cos(a1), np.sin(a1)], axis=1)
    r_ee = r_j2 + link * np.stack([np.cos(a2), np.sin(a2)], axis=1)
    return np.stack([r_j1, r_j2, r_ee], axis=1)


def _chord(a: np.ndarray, b: np.ndarray, half: np.ndarray, yaw: float) -> np.ndarray:
    """Length of the part of each segment a → b inside the open rectangle (Liang–Barsky)."""
    c, s = np.cos(yaw), np.sin(yaw)
    rot_t = np.array([[c, s], [-s, c]])  # world → box frame
    pa = (a - BOX_CENTER[:2]) @ rot_t.T
    d = (b - a) @ rot_t.T
    lo, hi = np.zeros(len(a)), np.ones(len(a))
    for k in range(2):
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (-half[k] - pa[:, k]) / d[:, k]
            t2 = (half[k] - pa[:, k]) / d[:, k]
        parallel = np.abs(d[:, k]) < 1e-15
        inside = np.abs(pa[:, k]) < half[k]
        t_in = np.where(parallel, np.where(inside, 0.0, np.inf), np.minimum(t1, t2))
        t_out = np.where(parallel, np.where(inside, 1.0, -np.inf), np.maximum(t1, t2))
        lo, hi = np.maximum(lo, t_in), np.minimum(hi, t_out)
    return np.maximum(hi - lo, 0.0) * np.linalg.norm(b - a, axis=1)


def _point_box_distance(x: np.ndarray, half: np.ndarray, yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    local = (x - BOX_CENTER[:2]) @ np.array([[c, s], [-s, c]]).T
    return np.linalg.norm(np.maximum(np.abs(local) - half, 0.0), axis=1)


def _configurations(chaser: ChaserModel, rng: np.random.Generator, j1: np.ndarray, link: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Random q (B, 6) whose arm passes near BOX_CENTER, and their chains (B, 3, 2)."""
    n = N_CONFIGS
    psi = rng.uniform(-np.pi, np.pi, n)
    theta = rng.uniform(chaser.lower_limits, chaser.upper_limits, size=(n, 2))
    chain0 = _chain(psi, theta, np.zeros((n, 2)), j1, link)
    # a point of the arm (0.45 m past joint 1 up to the end effector) lands near the box centre
    arc = rng.uniform(0.75 * link, 2.0 * link, n)
    on2 = arc > link
    u = np.where(on2, arc - link, arc)[:, None] / link
    a = np.where(on2[:, None], chain0[:, 1], chain0[:, 0])
    b = np.where(on2[:, None], chain0[:, 2], chain0[:, 1])
    point = a + u * (b - a)
    radius, angle = 0.3 * np.sqrt(rng.uniform(size=n)), rng.uniform(-np.pi, np.pi, n)
    offset = radius[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    p = BOX_CENTER[:2] + offset - point
    q = np.column_stack([p, np.cos(psi), np.sin(psi), theta])
    return q, _chain(psi, theta, p, j1, link)


@pytest.fixture(scope="module", params=range(len(BOXES)),
                ids=lambda i: "box{}x{}@{}".format(*BOXES[i]))
def case(request: pytest.FixtureRequest, planar: ChaserModel) -> dict:
    """One box; configurations around it with coal's verdicts and both methods' answers."""
    size_x, size_y, yaw = BOXES[request.param]
    j1, link, _, r = _geometry(planar)
    rng = np.random.default_rng(1000 + request.param)
    q, chain = _configurations(planar, rng, j1, link)
    box = _box(size_x, size_y, yaw)
    # the point test never looks at the satellite body: compare the links only
    coal_scene = CollisionScene(planar, [box], CollisionOptions(base_vs_obstacles=False))
    coal_hit = coal_scene.collides(q)
    dist = np.array([coal_scene.min_distance(qi) for qi in q])
    points = {h: CollisionScene(planar, [box], CollisionOptions(method="points", h_rrt=h))
              .collides(q) for h in H_LEVELS}
    half = 0.5 * np.array([size_x, size_y])
    chord = np.max([_chord(chain[:, i], chain[:, i + 1], half, yaw) for i in range(2)], axis=0)
    return {"q": q, "coal": coal_hit, "dist": dist, "points": points, "chord": chord,
            "joint1_gap": _point_box_distance(chain[:, 0], half, yaw), "link": link, "r": r,
            "min_side": min(size_x, size_y)}


def test_the_sample_straddles_the_boundary(case: dict) -> None:
    dist, r = case["dist"], case["r"]
    assert np.array_equal(case["coal"], dist < 0.0)  # coal's signed distance and its verdict
    # enough configurations well clear, deep inside, and in the thin band only coal sees
    assert np.sum(dist > 0.02) > 200
    assert np.sum(dist < -(case["link"] / H_LEVELS[0] / 2 + r)) > 100
    assert np.sum((dist < 0.0) & (case["chord"] == 0.0)) > 5


@pytest.mark.parametrize("h", H_LEVELS)
def test_points_inside_are_exactly_the_axis_chords_longer_than_the_spacing(case: dict, h: int
                                                                           ) -> None:
    hit, chord = case["points"][h], case["chord"]
    spacing = case["link"] / h
    assert not np.any(hit & (chord <= 0.0))  # a sample inside ⇒ the axis enters the box
    assert np.all(hit[chord > spacing * (1 + 1e-9)])  # a chord longer than s holds a sample
    # and the chords in between are really sometimes missed, sometimes seen
    band = (chord > 0.0) & (chord <= spacing)
    if np.sum(band) > 20:
        assert 0 < np.sum(hit[band]) < np.sum(band)


@pytest.mark.parametrize("h", H_LEVELS)
def test_point_method_agrees_with_coal_away_from_the_boundary(case: dict, h: int) -> None:
    hit, coal_hit, dist, r = case["points"][h], case["coal"], case["dist"], case["r"]
    spacing = case["link"] / h
    # never a collision coal does not see (so every clear configuration is clear for both)
    assert not np.any(hit & ~coal_hit)
    assert not np.any(hit[dist > 0.0])
    # every contact deeper than s/2 + r is seen (the bound needs box sides ≥ s and joint 1,
    # the one chain point the test never samples, farther than s from the box)
    assert spacing <= case["min_side"] + 1e-12
    deep = (dist < -(0.5 * spacing + r) - 1e-6) & (case["joint1_gap"] > spacing)
    assert np.sum(deep) > 50
    assert np.all(hit[deep])


def test_disagreement_shrinks_as_h_rrt_grows(case: dict) -> None:
    coal_hit, dist, r = case["coal"], case["dist"], case["r"]
    misses = []
    for coarse, fine in zip(H_LEVELS, H_LEVELS[1:], strict=False):
        # every sample of h is a sample of 2h: detections only grow
        assert not np.any(case["points"][coarse] & ~case["points"][fine])
    for h in H_LEVELS:
        missed = coal_hit & ~case["points"][h]
        misses.append(int(missed.sum()))
        # what is missed (joint 1 away from the box) lies in the band the spacing allows
        spacing = case["link"] / h
        away = case["joint1_gap"] > spacing
        assert np.all(dist[missed & away] >= -(0.5 * spacing + r) - 1e-6)
    assert misses == sorted(misses, reverse=True)
    assert misses[-1] < misses[0]
    # with the finest points, what is left are contacts whose axis chord is shorter than the
    # spacing, most of them not reaching the axis at all (the cylinder's 1 cm radius)
    finest = coal_hit & ~case["points"][H_LEVELS[-1]]
    assert np.all(case["chord"][finest] <= case["link"] / H_LEVELS[-1])
    assert np.sum(case["chord"][finest] == 0.0) > 0.5 * np.sum(finest)


def test_the_link_geometry_is_what_the_bounds_assume(planar: ChaserModel) -> None:
    """Tables I–II: 0.6 m links from (0.4, 0) m on the satellite; 1 cm collision cylinders
    (a link of width 0 would make the point method exact up to the spacing)."""
    j1, link, ee, r = _geometry(planar)
    assert link == pytest.approx(0.6) and r == pytest.approx(0.01)
    assert np.allclose(j1, [0.4, 0.0]) and np.allclose(ee, [0.6, 0.0])


@pytest.mark.parametrize("shape", ["sphere", "cylinder"])
def test_point_method_refuses_discs(planar: ChaserModel, shape: str) -> None:
    """Algorithm 3 is defined for boxes: a disc (planar sphere or cylinder) is refused, not
    silently treated as free space."""
    disc = Obstacle(shape, BOX_CENTER.copy(), np.zeros(3), radius=0.05, length=1.0,
                    prism_height_m=PLANAR_PRISM_HEIGHT,
                    name="disc")
    with pytest.raises(ValueError, match="boxes only"):
        CollisionScene(planar, [_box(0.1, 0.1, 0.0), disc], CollisionOptions(method="points"))
    # coal takes the disc: a configuration with the arm through its centre collides
    coal_scene = CollisionScene(planar, [disc], CollisionOptions(base_vs_obstacles=False))
    j1, link, _, _ = _geometry(planar)
    p = BOX_CENTER[:2] - j1 - np.array([0.3, 0.0])  # link 1's middle at the disc centre
    q = np.array([[p[0], p[1], 1.0, 0.0, 0.0, 0.0]])
    assert coal_scene.collides(q)[0]
    assert coal_scene.min_distance(q[0]) < -0.04
