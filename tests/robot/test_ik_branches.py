"""The goal's IK branches: the choice is the nearest collision-free one 200 random seeds find."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ffplan.bases.rotations import quat_to_matrix, zyx_to_quat
from ffplan.collision import CollisionScene
from ffplan.collision.obstacles import Obstacle
from ffplan.dynamics.state import com_in_base, configuration
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.ik import IKGoal, _solve_from, end_effector_pose, goal_branches
from ffplan.robot.ik_branches import BranchSearch, branch_flips, nearest_turn

GOAL_ZYX = np.array([0.05, -0.03, 0.02])  # goal base attitude: a few degrees about each axis
Q_GOAL = zyx_to_quat(GOAL_ZYX)
R_GOAL = quat_to_matrix(Q_GOAL)
UR5_START = np.array([-1.475, -0.67, -1.893, -2.15, -1.571, 3.045])  # ur5_capture's start
PANDA_START = np.array([0.3, -0.6, 0.2, -2.2, 0.1, 1.8, 0.6])


def _free(chaser: ChaserModel, scene: CollisionScene, r_cm: np.ndarray):  # type: ignore[no-untyped-def]
    def is_free(theta: np.ndarray) -> bool:
        q = configuration(chaser, theta, Q_GOAL, r_cm)
        return not bool(scene.collides(q[None, :])[0])
    return is_free


def _random_search(chaser: ChaserModel, target: np.ndarray, rot: np.ndarray | None,
                   r_cm: np.ndarray, start: np.ndarray, is_free, n_seeds: int = 200  # type: ignore[no-untyped-def]
                   ) -> float:
    """Least joint travel of the collision-free solutions from ``n_seeds`` uniform DLS seeds
    (the search that covered the branches unevenly), another generator than the search's."""
    lo, hi = chaser.lower_limits, chaser.upper_limits
    best = np.inf
    for seed in np.random.default_rng(2026).uniform(lo, hi, size=(n_seeds, chaser.n_joints)):
        theta, res = _solve_from(chaser, seed, target, rot, R_GOAL, r_cm, 200, 1e-10)
        theta = nearest_turn(theta, start, lo, hi)
        if res < 1e-10 and np.all(theta > lo) and np.all(theta < hi) and is_free(theta):
            best = min(best, float(np.linalg.norm(theta - start)))
    return best


def _search(chaser: ChaserModel, target: np.ndarray, rot: np.ndarray | None, r_cm: np.ndarray,
            start: np.ndarray, is_free) -> BranchSearch:  # type: ignore[no-untyped-def]
    return goal_branches(chaser, IKGoal(target, R_GOAL, r_cm, rot), start, is_free=is_free)


def _joint_position(chaser: ChaserModel, theta: np.ndarray, r_cm: np.ndarray,
                    joint: str) -> np.ndarray:
    model = chaser.model
    data = model.createData()
    pin.forwardKinematics(model, data, configuration(chaser, theta, Q_GOAL, r_cm))
    return np.array(data.oMi[model.getJointId(joint)].translation)


def _check_branches(chaser: ChaserModel, found: BranchSearch, target: np.ndarray,
                    rot: np.ndarray | None, r_cm: np.ndarray, start: np.ndarray) -> None:
    """Every branch reaches the goal, within the limits, distinct, travel as reported."""
    for b in found.branches:
        p, R, _ = end_effector_pose(chaser, b.joints, R_GOAL, r_cm)
        assert np.linalg.norm(p - target) < 1e-8
        if rot is not None:
            assert np.linalg.norm(pin.log3(R.T @ rot)) < 1e-8
        assert np.all(b.joints > chaser.lower_limits) and np.all(b.joints < chaser.upper_limits)
        assert b.travel_rad == pytest.approx(float(np.linalg.norm(b.joints - start)))
    for i, a in enumerate(found.branches):
        for b in found.branches[i + 1:]:
            assert np.max(np.abs(a.joints - b.joints)) > 0.2


@pytest.mark.slow
@pytest.mark.parametrize("offset", [np.array([0.4, -0.5, 0.9, 0.3, -0.6, 0.2]),
                                    np.array([2.6, 0.8, -0.7, 1.1, 0.9, -1.0]),
                                    np.array([0.2, 0.3, 0.4, -0.3, 0.5, 0.1])])
def test_ur5_pose_goal_is_the_nearest_branch_200_seeds_find(ur5, offset) -> None:  # type: ignore[no-untyped-def]
    r_cm = com_in_base(ur5, UR5_START)
    target, rot, _ = end_effector_pose(ur5, UR5_START + offset, R_GOAL, r_cm)
    is_free = _free(ur5, CollisionScene(ur5, []), r_cm)
    found = _search(ur5, target, rot, r_cm, UR5_START, is_free)
    _check_branches(ur5, found, target, rot, r_cm, UR5_START)
    assert 2 <= len(found.branches) <= 8  # a 6R arm has at most 8 branches for a pose
    best = _random_search(ur5, target, rot, r_cm, UR5_START, is_free)
    assert found.branches[0].collision_free
    assert found.branches[0].travel_rad <= best + 1e-6


@pytest.mark.slow
def test_ur5_branch_blocked_at_the_elbow_gives_the_next_nearest(ur5) -> None:  # type: ignore[no-untyped-def]
    """A box where the start branch's elbow ends: the choice is another branch, and still the
    nearest collision-free one that 200 random seeds find."""
    r_cm = com_in_base(ur5, UR5_START)
    offset = np.array([0.2, 0.3, 0.4, -0.3, 0.5, 0.1])
    target, rot, _ = end_effector_pose(ur5, UR5_START + offset, R_GOAL, r_cm)
    open_choice = _search(ur5, target, rot, r_cm, UR5_START,
                          _free(ur5, CollisionScene(ur5, []), r_cm)).branches[0]
    elbow = _joint_position(ur5, open_choice.joints, r_cm, "elbow_joint")
    box = Obstacle("box", elbow, np.zeros(3), size=np.full(3, 0.08), name="box")
    is_free = _free(ur5, CollisionScene(ur5, [box]), r_cm)
    assert not is_free(open_choice.joints)
    found = _search(ur5, target, rot, r_cm, UR5_START, is_free)
    chosen = found.branches[0]
    assert chosen.collision_free and chosen.travel_rad > open_choice.travel_rad
    assert any(not b.collision_free for b in found.branches)  # the blocked one, reported
    assert chosen.travel_rad <= _random_search(ur5, target, rot, r_cm, UR5_START,
                                               is_free) + 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("with_rotation", [True, False])
def test_panda_goal_is_the_nearest_solution_200_seeds_find(panda, with_rotation) -> None:  # type: ignore[no-untyped-def]
    """A redundant goal (one self-motion direction with the rotation, four without)."""
    r_cm = com_in_base(panda, PANDA_START)
    other = PANDA_START + np.array([0.5, 0.4, -0.6, 0.5, 0.7, -0.4, 0.3])
    target, R, _ = end_effector_pose(panda, other, R_GOAL, r_cm)
    rot = R if with_rotation else None
    is_free = _free(panda, CollisionScene(panda, []), r_cm)
    found = _search(panda, target, rot, r_cm, PANDA_START, is_free)
    _check_branches(panda, found, target, rot, r_cm, PANDA_START)
    best = _random_search(panda, target, rot, r_cm, PANDA_START, is_free)
    assert found.branches[0].travel_rad <= best + 1e-6
    # the slide along the self-motion ends where the travel gradient is normal to it
    J = end_effector_pose(panda, found.branches[0].joints, R_GOAL, r_cm)[2]
    J = J if with_rotation else J[:3]
    g = found.branches[0].joints - PANDA_START
    tangential = g - np.linalg.pinv(J) @ (J @ g)
    assert np.linalg.norm(tangential) < 1e-2 * np.linalg.norm(g)


def test_branch_search_is_deterministic(ur5) -> None:  # type: ignore[no-untyped-def]
    r_cm = com_in_base(ur5, UR5_START)
    target, rot, _ = end_effector_pose(ur5, UR5_START + 0.3, R_GOAL, r_cm)
    runs = [_search(ur5, target, rot, r_cm, UR5_START, None) for _ in range(2)]
    assert runs[0].dls_runs == runs[1].dls_runs
    for a, b in zip(runs[0].branches, runs[1].branches, strict=True):
        assert np.array_equal(a.joints, b.joints) and a.seed == b.seed


def test_branch_flips_of_a_6r_and_a_7r_arm() -> None:
    """Shoulder (2 conventions) × elbow × wrist combinations, then each joint's sign alone."""
    for n, elbow in ((6, 2), (7, 3)):
        flips = dict(branch_flips(n))
        assert len(flips) == 3 * 2 * 2 - 1 + n
        assert flips["elbow"] == {elbow: "neg"}
        assert flips["wrist"] == {n - 3: "pi", n - 2: "neg", n - 1: "pi"}
        assert flips["shoulder+elbow+wrist"].keys() == {0, 1, elbow, n - 3, n - 2, n - 1}
    assert len(branch_flips(2)) == 2  # a planar two-link arm: the elbow's sign


def test_summary_names_the_branch_a_plan_ends_at(ur5) -> None:  # type: ignore[no-untyped-def]
    r_cm = com_in_base(ur5, UR5_START)
    target, rot, _ = end_effector_pose(ur5, UR5_START + 0.3, R_GOAL, r_cm)
    found = _search(ur5, target, rot, r_cm, UR5_START, None)
    assert len(found.branches) >= 2
    second = found.branches[1]
    out = found.to_json(second.joints + 0.01)
    assert out["chosen"] == 0 and out["planned_to"] == 1 and out["dls_runs"] == found.dls_runs
    assert out["branches"][1]["travel_rad"] == second.travel_rad
    assert [b["travel_rad"] for b in out["branches"]] == sorted(
        b["travel_rad"] for b in out["branches"])  # no collision checker: by travel
    assert found.to_json(second.joints + 1.0)["planned_to"] is None
