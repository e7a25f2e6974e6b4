"""The free target's motion against closed forms and the conservation laws of a free body.

Measured (``python benchmarks/target_accuracy.py``): over 60 s of a 5°/s spin, at the default
step, the attitude is within 1.7e-11 rad of the axisymmetric closed form, the inertial angular
momentum and the kinetic energy drift by 4.5e-12 and 3.2e-13 relative.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ffplan.errors import OptionError
from ffplan.target import TargetMotion
from ffplan.task import EndEffectorGoal

DEG = np.pi / 180.0
R0 = Rotation.from_euler("ZYX", [0.3, -0.4, 0.7]).as_matrix()
AXIS = np.array([0.6, -0.48, 0.64])  # unit, oblique
SPIN = 5.0 * DEG * AXIS  # rad/s in CS_ine
#: triaxial principal moments (kg·m²), the principal axes turned in the body frame
AXES = Rotation.from_euler("ZYX", [0.2, 0.5, -0.1]).as_matrix()
TRIAXIAL = AXES @ np.diag([2.0, 3.0, 4.0]) @ AXES.T
T60 = np.linspace(0.0, 60.0, 1201)


def exp_so3(rotvec: np.ndarray) -> np.ndarray:
    return Rotation.from_rotvec(rotvec).as_matrix()


def angle_between(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """Rotation angles (rad) of Raᵀ·Rb, batched."""
    return np.linalg.norm(Rotation.from_matrix(np.einsum("nji,njk->nik", Ra, Rb)).as_rotvec(),
                          axis=-1)


def momentum_and_energy(motion: TargetMotion, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inertial angular momentum R·I·ω_b (kg·m²/s) and kinetic energy (J) at the times t."""
    assert motion.inertia is not None
    _, R = motion.pose(t)
    w_b = motion.body_rate(t)
    return (np.einsum("nij,jk,nk->ni", R, motion.inertia, w_b),
            0.5 * np.einsum("ni,ij,nj->n", w_b, motion.inertia, w_b))


def test_a_constant_spin_turns_about_its_fixed_axis():
    motion = TargetMotion(np.zeros(3), R0, SPIN)
    _, R = motion.pose(T60)
    assert np.array_equal(R[0], R0)
    exact = np.einsum("nij,jk->nik", exp_so3(T60[:, None] * SPIN), R0)
    assert np.max(np.abs(R - exact)) < 1e-14
    assert np.max(np.abs(np.einsum("nij,j->ni", R, R0.T @ AXIS) - R0 @ R0.T @ AXIS)) < 1e-14
    assert T60[200] == 10.0
    assert np.degrees(angle_between(R[:1], R[200:201]))[0] == pytest.approx(50.0, rel=1e-12)
    _, omega = motion.twist(T60)
    assert np.max(np.abs(omega - SPIN)) < 1e-16
    np.testing.assert_allclose(motion.body_rate(T60), np.tile(R0.T @ SPIN, (T60.size, 1)),
                               atol=1e-17)


def test_an_isotropic_inertia_gives_the_constant_spin():
    free = TargetMotion(np.zeros(3), R0, SPIN)
    sphere = TargetMotion(np.zeros(3), R0, SPIN, inertia=3.0 * np.eye(3))
    # RK4's truncation of the exponential of a constant rate: 2.7e-11 rad after 60 s
    assert np.max(angle_between(free.pose(T60)[1], sphere.pose(T60)[1])) < 1e-10
    assert np.max(np.abs(free.twist(T60)[1] - sphere.twist(T60)[1])) < 1e-15


def test_momentum_and_energy_are_conserved_while_it_tumbles():
    motion = TargetMotion(np.zeros(3), R0, SPIN, inertia=TRIAXIAL)
    L, E = momentum_and_energy(motion, T60)
    assert np.max(np.abs(L - L[0])) / np.linalg.norm(L[0]) <= 1e-9
    assert np.max(np.abs(E - E[0])) / E[0] <= 1e-9
    np.testing.assert_allclose(L[0], R0 @ TRIAXIAL @ R0.T @ SPIN, rtol=1e-14)
    # and the motion is not a constant spin: ω in CS_ine wanders (it is L that stays)
    _, omega = motion.twist(T60)
    assert np.degrees(np.max(np.arccos(np.clip(omega @ SPIN / np.linalg.norm(omega, axis=1)
                                               / np.linalg.norm(SPIN), -1, 1)))) > 5.0


@pytest.mark.parametrize("principal", [0, 2])  # the major and minor axes (stable spins)
def test_a_spin_about_a_principal_axis_stays_constant(principal: int):
    spin = R0 @ AXES[:, principal] * 5.0 * DEG
    motion = TargetMotion(np.zeros(3), R0, spin, inertia=TRIAXIAL)
    np.testing.assert_allclose(motion.body_rate(T60), np.tile(R0.T @ spin, (T60.size, 1)),
                               rtol=0, atol=1e-15)
    constant = TargetMotion(np.zeros(3), R0, spin)
    assert np.max(angle_between(motion.pose(T60)[1], constant.pose(T60)[1])) < 1e-10


def test_an_axisymmetric_body_precesses_as_its_closed_form():
    """ω_b turns about the symmetry axis at ν = (I_t − I_a)·ω_3 / I_t; R follows in closed form."""
    It, Ia = 3.0, 5.0
    inertia = np.diag([It, It, Ia])
    motion = TargetMotion(np.zeros(3), R0, SPIN, inertia=inertia)
    w_b0 = R0.T @ SPIN
    L = R0 @ inertia @ w_b0
    nu = (It - Ia) * w_b0[2] / It
    exact = np.einsum("nij,jk,nkl->nil", exp_so3(T60[:, None] * L / It), R0,
                      exp_so3(T60[:, None] * nu * np.array([0.0, 0.0, 1.0])))
    assert np.max(angle_between(exact, motion.pose(T60)[1])) < 1e-9
    # the body rate precesses: its direction in the body turns, by ν·t about e3
    w_b = motion.body_rate(T60)
    turned = np.unwrap(np.arctan2(w_b[:, 1], w_b[:, 0]) - np.arctan2(w_b0[1], w_b0[0]))
    np.testing.assert_allclose(turned, -nu * T60, atol=1e-9)  # ω_b turns by −ν t in the body
    assert np.degrees(abs(turned[-1])) > 100.0
    np.testing.assert_allclose(w_b[:, 2], w_b0[2], atol=1e-15)


def test_halving_the_step_cuts_the_error_sixteen_fold():
    """RK4's order, against the axisymmetric closed form at 60 s."""
    inertia = np.diag([3.0, 3.0, 5.0])
    w_b0 = R0.T @ SPIN
    L, nu = R0 @ inertia @ w_b0, (3.0 - 5.0) * w_b0[2] / 3.0
    t = np.array([60.0])
    exact = exp_so3(t[:, None] * L / 3.0) @ R0 @ exp_so3(t[:, None] * nu * np.eye(3)[2])
    errors = [angle_between(exact, TargetMotion(np.zeros(3), R0, SPIN, inertia=inertia,
                                                step_rad=step).pose(t)[1])[0]
              for step in (0.04, 0.02)]
    assert 12.0 < errors[0] / errors[1] < 20.0, errors


@pytest.mark.parametrize("inertia", [None, TRIAXIAL])
def test_a_frame_twist_is_the_derivative_of_its_pose(inertia):
    T_frame = np.eye(4)
    T_frame[:3, :3] = Rotation.from_euler("ZYX", [1.0, 0.2, -0.5]).as_matrix()
    T_frame[:3, 3] = [0.8, -0.3, 1.1]  # m from the target's CoM
    motion = TargetMotion(np.array([4.0, 1.0, -2.0]), R0, 20.0 * DEG * AXIS, inertia=inertia,
                          v=np.array([0.01, -0.02, 0.005]))
    frame = motion.frame(T_frame)
    t = np.array([0.0, 0.7, 13.37, 42.0]) + 1e-3
    dt = 1e-4  # central differences: measured within 1e-10 of the twist
    (p_minus, R_minus), (p_plus, R_plus) = frame.pose(t - dt), frame.pose(t + dt)
    v, omega = frame.twist(t)
    np.testing.assert_allclose((p_plus - p_minus) / (2 * dt), v, rtol=0, atol=1e-9)
    skew = np.einsum("nij,nkj->nik", (R_plus - R_minus) / (2 * dt), frame.pose(t)[1])
    np.testing.assert_allclose(np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], axis=1),
                               omega, rtol=0, atol=1e-9)
    assert np.max(np.abs(v - motion.v)) > 1e-3  # the rotation adds ω × r to the drift
    assert np.array_equal(motion.frame_pose(t, T_frame)[0], frame.pose(t)[0])
    assert np.array_equal(motion.frame_twist(t, T_frame)[0], v)


def test_a_grasp_frame_is_a_moving_end_effector_goal():
    T_grasp = np.eye(4)
    T_grasp[:3, 3] = [0.0, 0.0, 0.9]
    motion = TargetMotion(np.array([3.0, 0.0, 0.0]), R0, SPIN, inertia=TRIAXIAL)
    goal = EndEffectorGoal(np.zeros(3), motion=motion.frame(T_grasp))
    p, R = goal.pose_at(20.0)
    p_com, R_com = motion.pose(20.0)
    np.testing.assert_allclose(p, p_com[0] + R_com[0] @ T_grasp[:3, 3], rtol=0, atol=1e-15)
    assert np.linalg.norm(p - goal.pose_at(0.0)[0]) > 0.1  # it moved with the target
    assert R is not None and np.array_equal(R, R_com[0])


def test_the_centre_of_mass_drifts_at_its_constant_velocity():
    v = np.array([0.02, -0.01, 0.03])
    for inertia in (None, TRIAXIAL):
        motion = TargetMotion(np.array([1.0, 2.0, 3.0]), R0, SPIN, inertia=inertia, v=v)
        p, _ = motion.pose(T60)
        np.testing.assert_allclose(p, np.array([1.0, 2.0, 3.0]) + T60[:, None] * v,
                                   rtol=0, atol=1e-15)
        assert np.array_equal(motion.twist(T60)[0], np.tile(v, (T60.size, 1)))
    still = TargetMotion(np.zeros(3), R0, SPIN)
    assert np.array_equal(still.pose(T60)[0], np.zeros((T60.size, 3)))


def test_the_same_times_give_the_same_bits_in_any_order_or_batch():
    t = np.array([59.3, 0.0, 12.25, 12.25 + 1e-9, 33.0])
    batch = TargetMotion(np.zeros(3), R0, SPIN, inertia=TRIAXIAL).pose(t)[1]
    fresh = TargetMotion(np.zeros(3), R0, SPIN, inertia=TRIAXIAL)
    alone = np.concatenate([fresh.pose(tk)[1] for tk in t[::-1]])[::-1]
    assert np.array_equal(batch, alone)


@pytest.mark.parametrize("change,field", [
    ({"R0": 1.01 * R0}, "R0"),
    ({"omega0": [1.0, 2.0]}, "omega0"),
    ({"inertia": np.diag([1.0, 2.0, -3.0])}, "inertia"),
    ({"inertia": np.diag([1.0, 1.0, 3.0])}, "inertia"),  # I_3 > I_1 + I_2: no rigid body
    ({"inertia": np.array([[1.0, 0.1, 0], [0, 1.0, 0], [0, 0, 1.0]])}, "inertia"),
    ({"inertia": np.eye(3), "step_rad": 0.0}, "step_rad"),
])
def test_bad_fields_are_named(change: dict, field: str):
    args = {"p0": np.zeros(3), "R0": R0, "omega0": SPIN, **change}
    with pytest.raises(OptionError, match=rf"^{field}: "):
        TargetMotion(**args)


def test_bad_times_and_frames_are_refused():
    motion = TargetMotion(np.zeros(3), R0, SPIN)
    with pytest.raises(ValueError, match="starts at t = 0 s"):
        motion.pose(-1.0)
    with pytest.raises(OptionError, match="^T_body_frame: "):
        motion.frame(np.eye(3))
