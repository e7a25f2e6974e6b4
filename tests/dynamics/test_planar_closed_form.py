"""The paper's planar chaser against closed-form kinematics and dynamics (eq. 5–10, 18).

Everything "closed form" here is computed from the link geometry quoted in the paper (Tables
I–II), not read back from the Pinocchio model, so a wrong URDF, a wrong root joint or a wrong
coordinate conversion shows up as a mismatch.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ffplan.bases.rotations import yaw_to_matrix
from ffplan.dynamics.inverse import mass_matrix
from ffplan.dynamics.state import (
    com_in_base,
    configuration,
    momentum_map,
    momentum_world,
    zero_momentum_base_velocity,
)
from ffplan.robot.ik import IKGoal, end_effector_pose, solve_goal_joints

# Tables I–II of the paper
M_S, I_S = 60.0, 1.875  # satellite mass (kg), inertia about its CoM (kg m²)
P_J1 = np.array([0.4, 0.0])  # joint 1 in the satellite frame, from the satellite CoM (m)
L_LINK = 0.6  # link length (m)
M_LINK = np.array([4.5, 1.5])  # link masses (kg)
C_LINK = 0.3  # link CoM distance from its joint (m)
I_LINK = np.array([0.135, 0.045])  # link inertias about their CoM (kg m²)
M_TOT = M_S + M_LINK.sum()

THETA_START = np.array([0.982, -2.608])
THETA_GOAL = np.array([0.137, -1.521])
PSI_GOAL = 0.349


def e(phi: float) -> np.ndarray:
    return np.array([np.cos(phi), np.sin(phi)])


def perp(a: np.ndarray) -> np.ndarray:
    """ẑ × a for a planar vector."""
    return np.array([-a[1], a[0]])


def closed_form_blocks(theta: np.ndarray, psi: float, r_s: np.ndarray) -> dict[str, np.ndarray]:
    """A, B, D, E, F, N of eq. 5–10 for the 2-link arm, inertial coordinates [v_s, ω_s, θ̇]."""
    t1, t2 = theta
    phi1, phi2 = psi + t1, psi + t1 + t2
    j1 = r_s + yaw_to_matrix(psi)[:2, :2] @ P_J1
    r1 = j1 + C_LINK * e(phi1)
    j2 = j1 + L_LINK * e(phi1)
    r2 = j2 + C_LINK * e(phi2)
    # translational Jacobians of the link CoMs wrt θ (base fixed), 2×2
    JT1 = np.column_stack([C_LINK * perp(e(phi1)), np.zeros(2)])
    JT2 = np.column_stack(
        [L_LINK * perp(e(phi1)) + C_LINK * perp(e(phi2)), C_LINK * perp(e(phi2))]
    )
    JR1, JR2 = np.array([1.0, 0.0]), np.array([1.0, 1.0])
    links = [(M_LINK[0], I_LINK[0], r1, JT1, JR1), (M_LINK[1], I_LINK[1], r2, JT2, JR2)]
    A = M_TOT * np.eye(2)
    B = sum(m * perp(r - r_s) for m, _, r, _, _ in links).reshape(2, 1)
    D = sum(m * JT for m, _, _, JT, _ in links)
    E = np.array([[I_S + sum(i + m * (r - r_s) @ (r - r_s) for m, i, r, _, _ in links)]])
    F = sum(i * JR + m * perp(r - r_s) @ JT for m, i, r, JT, JR in links).reshape(1, 2)
    N = sum(i * np.outer(JR, JR) + m * JT.T @ JT for m, i, _, JT, JR in links)
    return {"A": A, "B": B, "D": D, "E": E, "F": F, "N": N}


def assemble(b: dict[str, np.ndarray]) -> np.ndarray:
    return np.block(
        [[b["A"], b["B"], b["D"]], [b["B"].T, b["E"], b["F"]], [b["D"].T, b["F"].T, b["N"]]]
    )


def to_inertial(psi: float) -> np.ndarray:
    """S with v_pin = S · [v_s(inertial), ω, θ̇]: the base linear velocity rotated into CS_s."""
    S = np.eye(5)
    S[:2, :2] = yaw_to_matrix(psi)[:2, :2].T
    return S


def random_thetas(planar, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(planar.lower_limits, planar.upper_limits, size=(count, 2))


def test_model_matches_paper_tables(planar) -> None:
    assert planar.base == "planar" and planar.n_joints == 2
    assert planar.total_mass == pytest.approx(M_TOT, abs=1e-12)
    assert planar.base_mass == pytest.approx(M_S, abs=1e-12)
    assert planar.base_inertia[2, 2] == pytest.approx(I_S, abs=1e-12)


@pytest.mark.parametrize("psi", [0.0, 0.349, -1.1, 2.9])
def test_mass_matrix_equals_closed_form_blocks(planar, psi: float) -> None:
    r_s = np.array([0.0, 0.0]) if psi == 0.0 else np.array([0.7, -1.3])
    for theta in random_thetas(planar, 6, seed=int(100 * abs(psi))):
        q = planar.neutral_q(theta)
        q[0:2] = r_s
        q[2:4] = [np.cos(psi), np.sin(psi)]
        M_pin = mass_matrix(planar, q)
        S = to_inertial(psi)
        M_inertial = S.T @ M_pin @ S  # kinetic energy ½ vᵀ M v in the paper's coordinates
        M_paper = assemble(closed_form_blocks(theta, psi, r_s))
        np.testing.assert_allclose(M_inertial, M_paper, rtol=0.0, atol=1e-10)
        # and the pinocchio matrix itself is the same at any base pose with ψ = 0
        np.testing.assert_allclose(
            mass_matrix(planar, planar.neutral_q(theta)), assemble(closed_form_blocks(
                theta, 0.0, np.zeros(2))), rtol=0.0, atol=1e-10)


def test_momentum_map_equals_closed_form_reduction(planar) -> None:
    for theta in random_thetas(planar, 8, seed=7):
        b = closed_form_blocks(theta, 0.0, np.zeros(2))
        Ainv = np.linalg.inv(b["A"])
        E_star = b["E"] - b["B"].T @ Ainv @ b["B"]
        F_star = b["F"] - b["B"].T @ Ainv @ b["D"]
        omega_row = -np.linalg.solve(E_star, F_star)  # 1×2
        Mmap = momentum_map(planar, theta)  # rows vx, vy (CS_s, = inertial at ψ = 0), ω
        assert Mmap.shape == (3, 2)
        np.testing.assert_allclose(Mmap[2:3], omega_row, rtol=0.0, atol=1e-10)
        # the linear rows give zero linear momentum: A v + B ω + D θ̇ = 0 for every θ̇
        lin = b["A"] @ Mmap[:2] + b["B"] @ Mmap[2:3] + b["D"]
        np.testing.assert_allclose(lin, 0.0, atol=1e-10)
        # and the angular-momentum row vanishes too
        ang = b["B"].T @ Mmap[:2] + b["E"] @ Mmap[2:3] + b["F"]
        np.testing.assert_allclose(ang, 0.0, atol=1e-10)


@pytest.mark.parametrize("psi", [0.0, 0.349, -2.0])
def test_zero_momentum_velocity_has_zero_world_momentum(planar, psi: float) -> None:
    rng = np.random.default_rng(3)
    for theta in random_thetas(planar, 5, seed=11):
        dtheta = rng.normal(size=2)
        vb = zero_momentum_base_velocity(planar, theta, dtheta)
        np.testing.assert_allclose(vb, momentum_map(planar, theta) @ dtheta, atol=1e-14)
        q = planar.neutral_q(theta)
        q[0:2] = rng.normal(size=2)
        q[2:4] = [np.cos(psi), np.sin(psi)]
        v = np.concatenate([vb, dtheta])
        h = momentum_world(planar, q, v)
        # the arm alone (base held still) would carry this much momentum
        v_arm = np.concatenate([np.zeros(3), dtheta])
        scale = np.linalg.norm(momentum_world(planar, q, v_arm))
        assert scale > 1e-2
        assert np.linalg.norm(h) <= 1e-12 * max(scale, 1.0)


def test_paper_start_and_goal_end_effector(planar) -> None:
    # eq. 18: the inertial frame is at the satellite's start position, so r_CM = c(θ_start)
    r_cm = com_in_base(planar, THETA_START)
    assert np.linalg.norm(r_cm[:2]) > 0.01  # the CoM is not at the satellite's centre
    # closed form of c(θ) in CS_s
    phi1, phi2 = THETA_START[0], THETA_START.sum()
    r1 = P_J1 + C_LINK * e(phi1)
    r2 = P_J1 + L_LINK * e(phi1) + C_LINK * e(phi2)
    c_closed = (M_LINK[0] * r1 + M_LINK[1] * r2) / M_TOT
    np.testing.assert_allclose(r_cm[:2], c_closed, atol=1e-12)

    for theta, psi, target in [
        (THETA_START, 0.0, (0.700, -0.100)),
        (THETA_GOAL, PSI_GOAL, (1.200, -0.100)),
    ]:
        R = yaw_to_matrix(psi)
        pos, _, _ = end_effector_pose(planar, theta, R, r_cm)
        np.testing.assert_allclose(pos[:2], target, atol=1e-3)
        assert abs(pos[2]) < 1e-12
        # the same through the full configuration (base placed by eq. 18) and pinocchio
        q = configuration(planar, theta, psi, r_cm)
        data = planar.model.createData()
        pin.framesForwardKinematics(planar.model, data, q)
        ee = np.array(data.oMf[planar.ee_frame_id].translation)
        np.testing.assert_allclose(ee, pos, atol=1e-12)
        np.testing.assert_allclose(pin.centerOfMass(planar.model, data, q), r_cm, atol=1e-12)
        # closed form: r_ee = r_s + R (P_J1 + L e(θ1) + L e(θ1 + θ2)), r_s = r_cm − R c(θ)
        Rp = R[:2, :2]
        c = com_in_base(planar, theta)[:2]
        ee_closed = r_cm[:2] - Rp @ c + Rp @ (
            P_J1 + L_LINK * e(theta[0]) + L_LINK * e(theta.sum())
        )
        np.testing.assert_allclose(ee[:2], ee_closed, atol=1e-12)


def test_goal_inverse_kinematics_returns_paper_joints(planar) -> None:
    r_cm = com_in_base(planar, THETA_START)
    R = yaw_to_matrix(PSI_GOAL)
    target = np.array([1.2, -0.1, 0.0])
    theta = solve_goal_joints(planar, IKGoal(target, R, r_cm), THETA_START)
    np.testing.assert_allclose(theta, THETA_GOAL, atol=2e-3)
    pos, _, _ = end_effector_pose(planar, theta, R, r_cm)
    np.testing.assert_allclose(pos, target, atol=1e-8)
