"""Cyclic seeds: closed joint loops turn the base, and a 90° planar turn is planned with them."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from tests.optimize.conftest import SCENARIOS

from ffplan.optimize import loop_shapes, loops
from ffplan.optimize.edges import EdgeChecker
from ffplan.planning.rrt_connect import densify
from ffplan.run.plan import plan
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import load_problem
from ffplan.simulation.replay import attitude_along


def _ends(p, need):
    return loops.LoopEnds(p.start_joints, p.start_att, p.goal_joints, p.goal_att, need)


def _checker(name: str) -> tuple[EdgeChecker, object]:
    p = load_problem(load_scenario(SCENARIOS / f"{name}.toml"))
    return EdgeChecker(p.chaser, p.scene, p.r_cm, 0.02), p


def test_a_closed_joint_loop_turns_the_base_the_same_from_any_attitude():
    """Holonomy: the body-frame rotation of a loop is left-invariant; reversed, it undoes it."""
    check, p = _checker("ur5_capture")
    z = p.start_joints
    circle = loop_shapes._circles(z, np.array([0.5]), [(1, 2)], 64)[0]
    turned = []
    for q0 in Rotation.random(3, random_state=4).as_quat():
        att = attitude_along(check.kin, circle, q0)
        turned.append((Rotation.from_quat(q0).inv() * Rotation.from_quat(att[-1])).as_rotvec())
    assert np.linalg.norm(turned[0]) > np.deg2rad(0.5)  # the loop does turn the base
    np.testing.assert_allclose(turned[1], turned[0], atol=1e-12)
    np.testing.assert_allclose(turned[2], turned[0], atol=1e-12)
    back = loop_shapes._rotations(check, circle[::-1][None])[0]
    assert np.linalg.norm(back + turned[0]) < 1e-6 * np.linalg.norm(turned[0])


def test_loops_are_combined_into_a_3d_rotation_they_then_produce():
    """NNLS over every joint pair's circle: the loops found turn the base by about the need."""
    check, p = _checker("ur5_capture")
    pairs = list(itertools.combinations(range(p.chaser.n_joints), 2))
    need = np.deg2rad(12.0) * np.array([0.6, 0.0, 0.8])
    z = 0.5 * (p.start_joints + p.goal_joints)
    solved = loop_shapes._solve_loops(check, z, 1.2, pairs, need, loop_shapes.LoopOptions())
    assert solved is not None
    path, _ = solved
    np.testing.assert_allclose(path[0], z)
    np.testing.assert_allclose(path[-1], z, atol=1e-12)
    done = loop_shapes._rotations(check, path[None])[0]
    # first order: the circles of different pairs do not commute, but the sum is close
    assert np.linalg.norm(done - need) < 0.3 * np.linalg.norm(need)


def test_a_planar_loop_seed_is_collision_free_and_nearly_reaches_a_90_degree_turn():
    """The seed of planar_turn_90 (straight-path gap 51.6°) followed with its own attitudes."""
    check, p = _checker("suite/planar_turn_90")
    need = loops.straight_path_need(p.chaser, p.start_joints, p.start_att, p.goal_joints,
                                    p.goal_att)
    seed = loops.loop_seed(check, _ends(p, need),
                           np.random.default_rng(0))
    assert seed is not None and seed.loops >= 2
    free, end = check.path(densify(seed.waypoints, 0.02), p.start_att)
    assert free
    np.testing.assert_allclose(seed.waypoints[0], p.start_joints)
    np.testing.assert_allclose(seed.waypoints[-1], p.goal_joints)
    # what a loop-free path leaves is 51.6°; the seed leaves a few degrees for the optimiser
    assert abs(np.rad2deg(float(end[0] - p.goal_att[0]))) < 10.0


@pytest.mark.slow
def test_the_one_row_programme_has_its_optimum_in_closed_form():
    """A rotation of one degree of freedom: the closed form is the linear programme's optimum."""
    from scipy.optimize import linprog

    rng = np.random.default_rng(0)
    for _ in range(30):
        a = rng.normal(size=6)
        need = float(rng.normal())
        c = loop_shapes._fewest_circles_one_row(a, need)
        lp = linprog(np.ones(6), A_eq=a[None], b_eq=[need], bounds=(0.0, None), method="highs")
        if lp.status != 0:
            assert c is None
            continue
        assert c is not None
        np.testing.assert_allclose(c, lp.x, atol=1e-12)
    # nothing turns back
    assert loop_shapes._fewest_circles_one_row(np.array([1.0, 2.0]), -0.3) is None


def test_a_90_degree_planar_turn_is_planned_through_loops():
    """planar_turn_90: no loop-free seed reaches it; the cyclic seed does, exactly."""
    sc = load_scenario(SCENARIOS / "suite" / "planar_turn_90.toml")
    out = plan(sc)
    s = out.summary
    assert s.success, s.reason
    assert s.straight_path_gap_deg > 50.0
    st = s.steering
    assert st is not None and st.seed is not None and st.seed.startswith("loops")
    assert st.seeds_tried[-1] == st.seed
    assert len(st.seed_times_s) == len(st.seeds_tried)
    assert all(t > 0 for t in st.seed_times_s)
    assert sum(st.seed_times_s) == pytest.approx(st.time_s, rel=0.05)
    assert s.final_base_attitude_error_deg < 1e-6
    assert s.final_end_effector_error_m < 1e-6
    assert not np.any(out.problem.scene.collides(out.replay.q, with_margin=True))


@pytest.mark.slow
def test_a_quarter_turn_the_other_way_is_planned_through_loops(tmp_path):
    """planar_turn_90 with the goal at -90° (gap 55.7°): stations the goal tree reaches."""
    text = (SCENARIOS / "suite" / "planar_turn_90.toml").read_text()
    old = "base_attitude = [1.5707963267948966]"
    assert old in text
    scenario = tmp_path / "turn_minus_90.toml"
    scenario.write_text(text.replace(old, "base_attitude = [-1.5707963267948966]"))
    s = plan(load_scenario(scenario)).summary
    assert s.success, s.reason
    assert s.straight_path_gap_deg > 50.0
    assert s.final_base_attitude_error_deg < 1e-6


def test_a_large_turn_gets_as_many_loops_as_it_needs_each_station_free_on_its_sweep():
    """planar_turn_180 (gap 194°): one loop turns a few to 20°, so the seed has more than the
    8 circles the loops were once capped at; the station holds its whole turn, and the seed,
    followed with its own attitudes, is collision-free and ends near the goal attitude."""
    check, p = _checker("suite/planar_turn_180")
    need = loops.straight_path_need(p.chaser, p.start_joints, p.start_att, p.goal_joints,
                                    p.goal_att)
    assert np.rad2deg(float(need[0])) > 180.0
    seed = loops.loop_seed(check, _ends(p, need),
                           np.random.default_rng([1, 0, 0, 1]))
    assert seed is not None
    assert seed.loops > 8
    free, end = check.path(densify(seed.waypoints, 0.02), p.start_att)
    assert free
    np.testing.assert_allclose(seed.waypoints[[0, -1]], [p.start_joints, p.goal_joints])
    assert abs(np.rad2deg(float(end[0] - p.goal_att[0]))) < 10.0
    # the station: where the path sits while the base turns; its sweep is free
    at = np.flatnonzero(np.all(np.isclose(seed.waypoints, seed.station), axis=1))
    assert at.size >= 2
    att = attitude_along(check.kin, densify(seed.waypoints[: at[-1] + 1], 0.02), p.start_att)
    a1 = attitude_along(check.kin, densify(seed.waypoints[: at[0] + 1], 0.02), p.start_att)[-1]
    assert loops._sweep_free(check, seed.station, np.atleast_1d(a1), np.atleast_1d(att[-1]),
                             np.deg2rad(3.0))


def test_stations_are_ranked_by_legs_and_loops_so_a_90_degree_turn_takes_few_large_circles():
    """planar_turn_90: the stations with the shortest legs, next to the straight path, have
    room for ~50 small circles only (a 160 rad seed); ranked by legs + estimated loops, the
    first station tried has room for a few large ones."""
    check, p = _checker("suite/planar_turn_90")
    need = loops.straight_path_need(p.chaser, p.start_joints, p.start_att, p.goal_joints,
                                    p.goal_att)
    for seed_number in (1, 2):
        seed = loops.loop_seed(check, _ends(p, need),
                                np.random.default_rng([seed_number, 0, 0, 1]))
        assert seed is not None
        assert 1 <= seed.loops <= 12
        assert loops._length(seed.waypoints) < 60.0


@pytest.mark.slow
def test_the_estimates_draw_until_they_have_stations_with_loops():
    """ur10_handle_sweep, seed 2: of the first 32 stations drawn only 2 had an estimated loop
    set, and after them the station with the shortest legs held only 42 small circles (a QP
    of 1,800 variables); drawing until 32 stations have loops (at most 128 draws), with the
    stations that have none tried last, the first station that passes has 25, and comparing
    it with three more stations (its QP would exceed 600 variables) gives 16."""
    check, p = _checker("suite/ur10_handle_sweep")
    need = loops.straight_path_need(p.chaser, p.start_joints, p.start_att, p.goal_joints,
                                    p.goal_att)
    seed = loops.loop_seed(check, _ends(p, need),
                           np.random.default_rng([2, 0, 0, 1]))
    assert seed is not None
    assert seed.loops <= 20


def test_a_station_whose_arm_is_hit_somewhere_on_its_turn_is_refused():
    """The sweep check: the start pose of planar_turn_90 turned a full circle hits the box."""
    check, p = _checker("suite/planar_turn_90")
    z = p.start_joints
    a0 = np.atleast_1d(p.start_att)
    assert loops._sweep_free(check, z, a0, a0 + np.deg2rad(1.0), np.deg2rad(3.0))
    assert not loops._sweep_free(check, z, a0, a0 + 2.0 * np.pi, np.deg2rad(3.0))


def test_a_later_cyclic_seed_avoids_the_stations_of_the_earlier_ones():
    check, p = _checker("suite/planar_turn_90")
    need = loops.straight_path_need(p.chaser, p.start_joints, p.start_att, p.goal_joints,
                                    p.goal_att)
    first = loops.loop_seed(check, _ends(p, need),
                            np.random.default_rng(0))
    assert first is not None
    second = loops.loop_seed(check, _ends(p, need),
                              np.random.default_rng(0), avoid=[first.station])
    assert second is not None
    assert np.linalg.norm(second.station - first.station) >= 0.3


def test_ellipses_pass_through_the_station_on_the_side_their_placement_names():
    z = np.array([0.1, -0.2, 0.3])
    for placement, (axis, sign) in enumerate([(0, -1), (0, 1), (1, -1), (1, 1)]):
        e = loop_shapes._ellipses(z, loop_shapes.LoopShape(0.4, 0.7, placement), [(0, 1)], 64)[0]
        np.testing.assert_allclose(e[[0, -1]], [z, z], atol=1e-12)
        np.testing.assert_allclose(e[:, 2], z[2])  # other joints stay
        centre = 0.5 * (e.max(axis=0) + e.min(axis=0))
        r = (0.4, 0.7)[axis]
        assert centre[axis] == pytest.approx(z[axis] + sign * r, abs=1e-3)
        assert np.ptp(e[:, 0]) == pytest.approx(0.8, abs=1e-3)
        assert np.ptp(e[:, 1]) == pytest.approx(1.4, abs=1e-3)
