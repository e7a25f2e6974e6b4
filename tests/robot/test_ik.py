"""Free-floating inverse kinematics on the 3D chasers: the goal is reached, or a clear error."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ffplan.bases.rotations import quat_to_matrix, zyx_to_quat
from ffplan.dynamics.state import com_in_base, configuration
from ffplan.errors import UnreachableGoalError
from ffplan.robot.ik import IKGoal, end_effector_pose, solve_goal_joints

BASE_ZYX = np.array([0.0524, 0.0349, 0.0])  # a base attitude of a few degrees: yaw 3°, pitch 2°


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_ik_reaches_a_pose_at_the_goal_attitude(name: str, request: pytest.FixtureRequest
                                                ) -> None:
    chaser = request.getfixturevalue(name)
    rng = np.random.default_rng(7)
    lo, hi = np.maximum(chaser.lower_limits, -2.5), np.minimum(chaser.upper_limits, 2.5)
    start = rng.uniform(lo, hi)
    r_cm = com_in_base(chaser, start)  # CS_ine at the start position of the satellite
    q_base = zyx_to_quat(BASE_ZYX)
    R_base = quat_to_matrix(q_base)
    # a reachable target: the pose of some other configuration at the goal attitude
    other = np.clip(start + rng.uniform(-0.6, 0.6, size=start.size), lo, hi)
    target_p, target_R, _ = end_effector_pose(chaser, other, R_base, r_cm)
    theta = solve_goal_joints(chaser, IKGoal(target_p, R_base, r_cm, target_R), start)
    assert np.all(theta > chaser.lower_limits) and np.all(theta < chaser.upper_limits)
    # checked with Pinocchio directly: base placed by the fixed CoM (eq. 18)
    q = configuration(chaser, theta, q_base, r_cm)
    data = chaser.model.createData()
    pin.framesForwardKinematics(chaser.model, data, q)
    frame = data.oMf[chaser.ee_frame_id]
    assert np.linalg.norm(np.array(frame.translation) - target_p) < 1e-8
    assert np.linalg.norm(pin.log3(np.array(frame.rotation).T @ target_R)) < 1e-8
    np.testing.assert_allclose(pin.centerOfMass(chaser.model, data, q), r_cm, atol=1e-10)


def test_ik_unreachable_goal_names_it(ur5) -> None:  # type: ignore[no-untyped-def]
    start = np.array([0.0, -1.2, 1.8, -3.8, -1.57, 0.0])
    r_cm = com_in_base(ur5, start)
    with pytest.raises(UnreachableGoalError, match=r"\[3, 0, 0\] m is out of reach"):
        solve_goal_joints(ur5, IKGoal(np.array([3.0, 0.0, 0.0]), np.eye(3), r_cm), start,
                          n_seeds=4)


def test_ik_prefers_the_solution_nearest_the_start(ur5) -> None:  # type: ignore[no-untyped-def]
    start = np.array([0.0, -1.2, 1.8, -3.8, -1.57, 0.0])
    r_cm = com_in_base(ur5, start)
    target, _, _ = end_effector_pose(ur5, start + 0.05, np.eye(3), r_cm)
    theta = solve_goal_joints(ur5, IKGoal(target, np.eye(3), r_cm), start)
    assert np.linalg.norm(theta - start) < 0.5  # not a far elbow-flipped or whole-turn twin
