"""The batched replay against the per-sample Pinocchio replay it replaced."""

from __future__ import annotations

import numpy as np
import pytest

from ffplan.bases.rotations import zyx_to_quat
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import (
    attitude_along,
    final_attitude,
    integrate_attitude,
    integrate_attitude_reference,
)


@pytest.mark.parametrize("name", ["planar", "ur5", "panda"])
def test_batched_attitude_equals_the_pinocchio_replay(name: str,
                                                      request: pytest.FixtureRequest) -> None:
    chaser = request.getfixturevalue(name)
    rng = np.random.default_rng(5)
    n = chaser.n_joints
    u = np.linspace(0.0, 1.0, 300)[:, None]
    theta = rng.uniform(-1, 1, n) + 0.8 * np.sin(2 * np.pi * u * rng.uniform(0.5, 2, n))
    att0 = 0.3 if chaser.base == "planar" else zyx_to_quat(np.array([0.3, -0.2, 0.1]))
    ref = integrate_attitude_reference(chaser, theta, att0)
    att = integrate_attitude(chaser, theta, att0)
    np.testing.assert_allclose(att, ref, atol=1e-13)
    assert np.ptp(ref, axis=0).max() > 1e-2  # the base does turn
    kin = BatchKinematics(chaser.model)
    both = final_attitude(kin, np.stack([theta, theta[::-1]]), att0)
    np.testing.assert_allclose(both[0], ref[-1], atol=1e-13)
    np.testing.assert_allclose(attitude_along(kin, theta[::-1], att0)[-1], both[1], atol=1e-13)
