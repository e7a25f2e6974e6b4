"""Batched kinematics against Pinocchio, one configuration at a time."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ffplan.dynamics.state import momentum_map
from ffplan.robot.kinematics import BatchKinematics


@pytest.mark.parametrize("name", ["planar", "ur5", "panda"])
def test_batched_momentum_map_equals_centroidal_map(name: str, request: pytest.FixtureRequest
                                                    ) -> None:
    chaser = request.getfixturevalue(name)
    kin = BatchKinematics(chaser.model)
    rng = np.random.default_rng(3)
    theta = rng.uniform(chaser.lower_limits, chaser.upper_limits, size=(7, chaser.n_joints))
    batched = kin.momentum_map(theta)
    for k in range(theta.shape[0]):
        ref = momentum_map(chaser, theta[k])  # (nv_base, n) in the base frame
        if chaser.base == "planar":
            np.testing.assert_allclose(batched[k][[0, 1, 5]], ref, atol=1e-12)
            np.testing.assert_allclose(batched[k][[2, 3, 4]], 0.0, atol=1e-12)
        else:
            np.testing.assert_allclose(batched[k], ref, atol=1e-12)


def test_batched_center_of_mass_equals_pinocchio(ur5) -> None:  # type: ignore[no-untyped-def]
    kin = BatchKinematics(ur5.model)
    theta = np.random.default_rng(4).uniform(-2, 2, size=(5, ur5.n_joints))
    com = kin.center_of_mass(theta)
    data = ur5.model.createData()
    for k in range(5):
        ref = pin.centerOfMass(ur5.model, data, ur5.neutral_q(theta[k]))
        np.testing.assert_allclose(com[k], ref, atol=1e-12)


def _free_flyer_arm_with_a_prismatic_joint() -> pin.Model:
    """A satellite with a revolute, a prismatic and an unaligned revolute joint."""
    model = pin.Model()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(root, pin.Inertia(50.0, np.zeros(3), np.diag([5.0, 6.0, 7.0])),
                            pin.SE3.Identity())
    rng = np.random.default_rng(8)
    parent = root
    for k, joint in enumerate([pin.JointModelRX(), pin.JointModelPY(),
                               pin.JointModelRevoluteUnaligned(0.6, 0.0, 0.8)]):
        place = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * 0.3)
        parent = model.addJoint(parent, joint, place, f"j{k}")
        lever = rng.normal(size=3) * 0.2
        model.appendBodyToJoint(parent, pin.Inertia(3.0 + k, lever, np.diag([0.1, 0.2, 0.3])),
                                pin.SE3.Identity())
    return model


@pytest.mark.parametrize("name", ["planar", "ur5", "panda", "prismatic"])
def test_the_compiled_momentum_map_is_numpys_row_by_row(name: str,
                                                        request: pytest.FixtureRequest) -> None:
    if name == "prismatic":
        model = _free_flyer_arm_with_a_prismatic_joint()
    else:
        model = request.getfixturevalue(name).model
    kin = BatchKinematics(model)
    n = model.njoints - 2
    theta = np.random.default_rng(5).uniform(-2.5, 2.5, size=(40, n))
    compiled = kin.momentum_map(theta)
    np.testing.assert_allclose(compiled, kin.momentum_map_numpy(theta), rtol=0, atol=1e-13)
    # a row does not depend on the batch it is in
    np.testing.assert_array_equal(compiled[7], kin.momentum_map(theta[7:8])[0])
