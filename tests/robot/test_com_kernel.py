"""The compiled centre of mass (the validity check's base placement) against Pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ffplan.robot.kinematics import BatchKinematics


@pytest.mark.parametrize("name", ["planar", "ur5", "panda"])
def test_compiled_center_of_mass_equals_pinocchio(name: str, request: pytest.FixtureRequest
                                                  ) -> None:
    chaser = request.getfixturevalue(name)
    kin = BatchKinematics(chaser.model, chaser.kind)
    rng = np.random.default_rng(7)
    theta = rng.uniform(np.maximum(chaser.lower_limits, -3.0),
                        np.minimum(chaser.upper_limits, 3.0), size=(9, chaser.n_joints))
    com = kin.center_of_mass_rows(theta)
    data = chaser.model.createData()
    for k in range(theta.shape[0]):
        ref = pin.centerOfMass(chaser.model, data, chaser.neutral_q(theta[k]))
        np.testing.assert_allclose(com[k], ref, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(com, kin.center_of_mass(theta), rtol=0.0, atol=1e-15)


@pytest.mark.parametrize("name", ["planar", "panda"])
def test_compiled_center_of_mass_of_a_row_does_not_depend_on_the_batch(
        name: str, request: pytest.FixtureRequest) -> None:
    chaser = request.getfixturevalue(name)
    kin = BatchKinematics(chaser.model, chaser.kind)
    theta = np.random.default_rng(8).uniform(-2.0, 2.0, size=(33, chaser.n_joints))
    batch = kin.center_of_mass_rows(theta)
    alone = np.concatenate([kin.center_of_mass_rows(theta[k : k + 1]) for k in range(33)])
    strided = kin.center_of_mass_rows(np.asfortranarray(theta)[::-1])[::-1]
    assert np.array_equal(batch, alone) and np.array_equal(batch, strided)


def test_compiled_planar_placement_is_the_numpy_one_bit_for_bit(planar) -> None:  # type: ignore[no-untyped-def]
    """Eq. 18's base placement and eq. 23's limits of the validity check, compiled and NumPy."""
    kin = BatchKinematics(planar.model, planar.kind)
    rng = np.random.default_rng(9)
    lower, upper = planar.lower_limits, planar.upper_limits
    theta = rng.uniform(lower - 0.3, upper + 0.3, size=(400, planar.n_joints))
    psi = rng.uniform(-7.0, 7.0, size=400)
    r_cm = np.array([0.31, -0.17, 0.0])
    q, ok = kin.planar_configurations(theta, psi, r_cm, lower, upper)
    assert np.array_equal(ok, np.all((theta > lower) & (theta < upper), axis=1))
    assert 0 < ok.sum() < len(ok)
    R = planar.kind.matrix(psi)
    p = r_cm[None, :] - np.einsum("bij,bj->bi", R, kin.center_of_mass_rows(theta))
    ref = np.concatenate([planar.kind.layout.root_q(p, psi), theta], axis=1)
    assert np.array_equal(q[ok], ref[ok])
