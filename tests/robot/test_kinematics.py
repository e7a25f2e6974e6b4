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
