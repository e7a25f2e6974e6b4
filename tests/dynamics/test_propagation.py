"""Batched RK4 propagation, forward simulation, inverse dynamics and batched kinematics.

Measured numbers (pin 4.1, seeds as below) that set the thresholds:

* Momentum over 10 s of tree extensions (100 × k_RK = 10 steps of 0.01 s, random bang-bang
  signs, then G_RRT damping), relative to the largest joint momentum ‖A_θ·θ̇‖ of the run:
  planar 4.3e-3, UR5 7.4e-4, Panda 9.7e-3. This is RK4 truncation, not a leak: halving dt
  (same controls) divides it by 18–26 (4th order). For the planar chaser it is almost all made
  in the damping half of each extension (|G_RRT|·dt·λ_max(H*⁻¹) = 0.82: stiff for a 0.01 s
  step; the bang-bang half alone leaves ~6e-9 relative per extension); 1e-9 over 10 s would
  need dt ≈ 2e-4. The tests assert the measured level (× ~3) and the convergence order.
* RK4 order over one extension: err(k=10, 0.01)/err(k=20, 0.005) ≈ 16–22 only while
  |g|·dt·λ_max ≲ 0.8 (planar with the paper's gain: 19–23 over seeds; UR5 at g = −2: 30,
  Panda at −0.5: 22–27, i.e. not yet asymptotic), so the 3D order test uses smaller gains.
* System CoM over 10 s of simulate_torques (dt = 1e-3, PD tracking + feed-forward), max
  |com − com₀| / arm reach: planar 1.5e-11, UR5 4.4e-12 → asserted ≤ 1e-9.
* RK4 stability: the paper's G_RRT = −5 N·m·s/rad with 0.01 s steps is beyond RK4's real-axis
  stability limit (2.785) for the 3D arms (|g|·dt·λ_max = 3.2 UR5, 11.1 Panda) — propagation
  diverges to NaN within 10 s. The 3D cases here use stable gains; the default-gain case is an
  xfail(strict) test below that documents it; ffplan refuses such a g_rrt (exit 2). The
  simulate_torques PD gains
  are accelerations (the PD term is scaled by the reduced inertia H*), so the defaults
  (kp = 100 s⁻², kd = 20 s⁻¹) are stable for every arm at dt = 1e-3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest

from ffplan.dynamics.inverse import forward_dynamics, joint_torques, mass_matrix
from ffplan.dynamics.propagation import BatchPropagator, BatchState, bang_bang_signs
from ffplan.dynamics.state import momentum_world, zero_momentum_base_velocity
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.forward import TorqueReference, TrackingOptions, simulate_torques

RK4_REAL_STABILITY = 2.785  # RK4's stability interval on the negative real axis


@dataclass(frozen=True)
class Case:
    fixture: str
    u_rrt: float
    g_rrt: float
    momentum_bound: float  # relative momentum after 10 s at dt = 0.01 (measured × ~3)
    kp: float = 100.0  # simulate_torques PD gains (defaults unless unstable at dt = 1e-3)
    kd: float = 20.0
    g_order: float = -5.0  # damping gain of the RK4-order test (|g|·dt·λ_max ≲ 0.8)


CASES = {
    "planar": Case("planar", 0.5, -5.0, 1.5e-2),
    "ur5": Case("ur5", 2.0, -2.0, 2.5e-3, g_order=-0.5),
    "panda": Case("panda", 2.0, -0.5, 3.0e-2, g_order=-0.15),
}


def chaser_of(request, name: str) -> ChaserModel:
    return request.getfixturevalue(CASES[name].fixture)


def identity_att(chaser: ChaserModel, batch: int) -> np.ndarray:
    if chaser.base == "planar":
        return np.zeros((batch, 1))
    return np.tile([0.0, 0.0, 0.0, 1.0], (batch, 1))


def q_of(chaser: ChaserModel, theta: np.ndarray, att: np.ndarray) -> np.ndarray:
    """Pinocchio q from propagated attitude and joints (base at the origin: irrelevant)."""
    q = chaser.neutral_q(theta)
    if chaser.base == "planar":
        q[2:4] = [np.cos(att[0]), np.sin(att[0])]
    else:
        q[3:7] = att / np.linalg.norm(att)
    return q


def joint_momentum(chaser: ChaserModel, q: np.ndarray, v: np.ndarray) -> float:
    """‖A_θ·θ̇‖: the momentum the arm's motion alone would carry."""
    data = chaser.model.createData()
    A = np.array(pin.computeCentroidalMap(chaser.model, data, q))
    return float(np.linalg.norm(A[:, chaser.nv_base :] @ v[chaser.nv_base :]))


def start_theta(chaser: ChaserModel, rng: np.random.Generator) -> np.ndarray:
    mid = 0.5 * (chaser.lower_limits + chaser.upper_limits)
    return mid + 0.3 * rng.uniform(-1.0, 1.0, chaser.n_joints)


def random_zero_momentum_batch(
    chaser: ChaserModel, rng: np.random.Generator, batch: int
) -> BatchState:
    lo, hi = chaser.lower_limits, chaser.upper_limits
    span = hi - lo
    theta = rng.uniform(lo + 0.1 * span, hi - 0.1 * span, size=(batch, chaser.n_joints))
    dtheta = rng.uniform(-0.5, 0.5, size=(batch, chaser.n_joints))
    v = np.array([
        np.concatenate([zero_momentum_base_velocity(chaser, t, d), d])
        for t, d in zip(theta, dtheta, strict=True)
    ])
    if chaser.base == "planar":
        att = rng.uniform(-np.pi, np.pi, size=(batch, 1))
    else:
        att = rng.normal(size=(batch, 4))
        att /= np.linalg.norm(att, axis=1, keepdims=True)
    return BatchState(theta, v, att)


def random_extensions(chaser: ChaserModel, seed: int, batch: int
                      ) -> tuple[BatchState, np.ndarray, np.ndarray]:
    """Zero-momentum start states, random bang-bang signs, forward (even) / backward rows."""
    rng = np.random.default_rng(seed)
    start = random_zero_momentum_batch(chaser, rng, batch)
    all_signs = bang_bang_signs(chaser.n_joints)
    signs = all_signs[rng.integers(0, all_signs.shape[0], size=batch)]
    return start, signs, np.where(np.arange(batch) % 2 == 0, 0.01, -0.01)


def run_extensions(
    chaser: ChaserModel, case: Case, signs: np.ndarray, theta0: np.ndarray, dt: float, k_rk: int
) -> tuple[float, float]:
    """Max world momentum and max joint momentum over consecutive extensions from rest."""
    prop = BatchPropagator(chaser, n_threads=1)
    state = BatchState(theta0[None].copy(), np.zeros((1, chaser.model.nv)),
                       identity_att(chaser, 1))
    h_max = scale = 0.0
    for s in signs:
        state, _ = prop.propagate(state, s[None], np.array([dt]), k_rk, case.u_rrt, case.g_rrt)
        q = q_of(chaser, state.theta[0], state.att[0])
        h_max = max(h_max, float(np.linalg.norm(momentum_world(chaser, q, state.v[0]))))
        scale = max(scale, joint_momentum(chaser, q, state.v[0]))
    assert np.all(np.isfinite(state.v))
    return h_max, scale


@pytest.mark.parametrize("name", ["planar", "ur5", "panda"])
def test_momentum_stays_zero_over_10s_of_extensions(request, name: str) -> None:
    chaser, case = chaser_of(request, name), CASES[name]
    rng = np.random.default_rng(0)
    theta0 = start_theta(chaser, rng)
    signs = rng.choice([-1.0, 1.0], size=(100, chaser.n_joints))
    h_coarse, scale = run_extensions(chaser, case, signs, theta0, 0.01, 10)
    assert scale > 0.1  # the arm really moved
    rel = h_coarse / scale
    # RK4 at 0.01 s cannot hold 1e-9 here (see module docstring): assert the measured level
    assert rel <= case.momentum_bound, f"relative momentum drift {rel:.3g}"
    # ... and that it is truncation error: same controls at dt/2 shrink it by ≥ 10 (4th order)
    h_fine, _ = run_extensions(chaser, case, signs, theta0, 0.005, 20)
    assert h_fine * 10.0 <= h_coarse, f"drift ratio {h_coarse / h_fine:.3g}"


def test_stable_gain_bound_for_the_cases(request) -> None:
    """The gains used above are inside RK4's stability interval; the paper's is for planar."""
    rng = np.random.default_rng(2)
    for name, case in CASES.items():
        chaser = chaser_of(request, name)
        nb = chaser.nv_base
        lam = 0.0
        for _ in range(20):
            theta = rng.uniform(chaser.lower_limits, chaser.upper_limits)
            M = mass_matrix(chaser, chaser.neutral_q(theta))
            H = M[nb:, nb:] - M[nb:, :nb] @ np.linalg.solve(M[:nb, :nb], M[:nb, nb:])
            lam = max(lam, float(np.linalg.eigvalsh(np.linalg.inv(H)).max()))
        assert abs(case.g_rrt) * 0.01 * lam < RK4_REAL_STABILITY, name


@pytest.mark.parametrize("name", ["ur5", "panda"])
@pytest.mark.xfail(strict=True, reason="G_RRT = -5 at t_RK = 0.01 s exceeds RK4's stability "
                   "limit for the 3D arms (|g|·dt·λmax(H*⁻¹) = 3.2 UR5, 11.1 Panda)")
def test_paper_damping_gain_is_stable_for_3d_arms(request, name: str) -> None:
    chaser = chaser_of(request, name)
    case = Case(CASES[name].fixture, 2.0, -5.0, 1.0)
    rng = np.random.default_rng(0)
    theta0 = start_theta(chaser, rng)
    signs = rng.choice([-1.0, 1.0], size=(100, chaser.n_joints))
    with np.errstate(all="ignore"):
        h, scale = run_extensions(chaser, case, signs, theta0, 0.01, 10)
    assert h <= 1e-2 * scale


def arm_reach(chaser: ChaserModel) -> float:
    m = chaser.model
    links = sum(
        float(np.linalg.norm(m.jointPlacements[j].translation)) for j in range(2, m.njoints)
    )
    return links + float(np.linalg.norm(m.frames[chaser.ee_frame_id].placement.translation))


@pytest.mark.slow  # a long physics test (seconds of 1 ms forward simulation per arm)
@pytest.mark.parametrize("name", ["planar", "ur5", "panda"])
def test_system_com_fixed_in_forward_simulation(request, name: str) -> None:
    chaser, case = chaser_of(request, name), CASES[name]
    n = chaser.n_joints
    rng = np.random.default_rng(0)
    theta0 = start_theta(chaser, rng)
    t = np.linspace(0.0, 10.0, 201)
    w = 2.0 * np.pi / 10.0 * 2.0 * np.arange(1, n + 1) / n
    theta_ref = theta0 + 0.3 * np.sin(w * t[:, None])
    dtheta_ref = 0.3 * w * np.cos(w * t[:, None])
    tau_ff = 0.2 * np.cos(0.7 * t[:, None] + np.arange(n))
    q0 = chaser.neutral_q(theta0)
    q0[:2] = [0.3, -0.2]
    if chaser.base != "planar":
        q0[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.1, -0.2, 0.3)).coeffs()
    v0 = np.concatenate([zero_momentum_base_velocity(chaser, theta0, dtheta_ref[0]), dtheta_ref[0]])
    sim = simulate_torques(chaser, q0, v0, TorqueReference(t, theta_ref, dtheta_ref, tau_ff),
                           TrackingOptions(kp=case.kp, kd=case.kd, dt=1e-3))
    data = chaser.model.createData()
    com = np.array([pin.centerOfMass(chaser.model, data, q) for q in sim.q])
    base = sim.q[:, :3]
    assert np.abs(base - base[0]).max() > 1e-3  # the satellite did move to compensate
    theta = sim.q[:, chaser.nq_base :]
    assert np.abs(theta - theta[0]).max() > 0.2  # and the arm moved
    drift = float(np.abs(com - com[0]).max()) / arm_reach(chaser)
    assert drift <= 1e-9, f"CoM drift {drift:.3g} of the reach"


def state_vector(s: BatchState) -> np.ndarray:
    return np.concatenate([s.theta, s.v, s.att], axis=1)


@pytest.mark.parametrize("name", ["planar", "ur5", "panda"])
def test_rk4_is_fourth_order_over_one_extension(request, name: str) -> None:
    chaser, case = chaser_of(request, name), CASES[name]
    rng = np.random.default_rng(5)
    start = random_zero_momentum_batch(chaser, rng, 1)
    signs = rng.choice([-1.0, 1.0], size=(1, chaser.n_joints))
    prop = BatchPropagator(chaser, n_threads=1)

    def final(k_rk: int, dt: float) -> np.ndarray:
        out, _ = prop.propagate(start.copy(), signs, np.array([dt]), k_rk, case.u_rrt,
                                case.g_order)
        return state_vector(out)[0]

    ref = final(160, 0.000625)
    e10 = np.linalg.norm(final(10, 0.01) - ref)
    e20 = np.linalg.norm(final(20, 0.005) - ref)
    assert e20 > 1e-13  # above round-off, so the ratio means something
    assert 10.0 <= e10 / e20 <= 22.0, f"error ratio {e10 / e20:.3g}"


@pytest.mark.parametrize("name", ["planar", "ur5", "panda"])
def test_batched_equals_one_by_one(request, name: str) -> None:
    chaser, case = chaser_of(request, name), CASES[name]
    B = 16
    start, signs, dt = random_extensions(chaser, 9, B)
    prop = BatchPropagator(chaser, n_threads=4)
    batched, _ = prop.propagate(start.copy(), signs, dt, 10, case.u_rrt, case.g_rrt)
    single_prop = BatchPropagator(chaser, n_threads=1)
    for b in range(B):
        one = BatchState(start.theta[b : b + 1].copy(), start.v[b : b + 1].copy(),
                         start.att[b : b + 1].copy())
        alone, _ = single_prop.propagate(one, signs[b : b + 1], dt[b : b + 1], 10,
                                         case.u_rrt, case.g_rrt)
        # each row is integrated on its own: the same bits in any batch, on any thread count
        np.testing.assert_array_equal(state_vector(alone)[0], state_vector(batched)[b])
    # forward and backward rows really went different ways
    moved = state_vector(batched) - state_vector(start)
    assert np.linalg.norm(moved[0] + moved[2]) < np.linalg.norm(moved[0]) + np.linalg.norm(moved[2])
    assert np.all(np.abs(moved[:, : chaser.n_joints]).max(axis=1) > 1e-4)


def _reference_extension(chaser: ChaserModel, start: BatchState, signs: np.ndarray,
                         dt: np.ndarray, k_rk: int, u: float, g: float) -> BatchState:
    """The control law integrated by textbook RK4 in NumPy, one pin.aba per state and stage."""
    model, data = chaser.model, chaser.model.createData()
    nvb, planar = chaser.nv_base, chaser.base == "planar"
    h = dt[:, None]

    def f(theta, v, att, bang):
        tau = signs * u if bang else np.sign(h) * g * v[:, nvb:]
        a = np.empty_like(v)
        for b in range(len(v)):
            a[b] = pin.aba(model, data, chaser.neutral_q(theta[b]), v[b],
                           np.concatenate([np.zeros(nvb), tau[b]]))
        if planar:
            datt = v[:, 2:3]
        else:
            x, y, z, w = att.T
            wx, wy, wz = v[:, 3:6].T
            datt = 0.5 * np.stack([w * wx + y * wz - z * wy, w * wy + z * wx - x * wz,
                                   w * wz + x * wy - y * wx, -x * wx - y * wy - z * wz], axis=1)
        return v[:, nvb:], a, datt

    th, v, att = start.theta, start.v, start.att
    for i in range(k_rk):
        bang = i < k_rk // 2
        k1 = f(th, v, att, bang)
        k2 = f(*(x + 0.5 * h * k for x, k in zip((th, v, att), k1, strict=True)), bang)
        k3 = f(*(x + 0.5 * h * k for x, k in zip((th, v, att), k2, strict=True)), bang)
        k4 = f(*(x + h * k for x, k in zip((th, v, att), k3, strict=True)), bang)
        th, v, att = (x + h / 6 * (a + 2 * b + 2 * c + d)
                      for x, a, b, c, d in zip((th, v, att), k1, k2, k3, k4, strict=True))
        if not planar:
            att = att / np.linalg.norm(att, axis=1, keepdims=True)
    return BatchState(th, v, att)


@pytest.mark.parametrize("name", ["planar", "ur5"])
def test_compiled_rk4_equals_a_textbook_numpy_rk4(request, name: str) -> None:
    chaser, case = chaser_of(request, name), CASES[name]
    start, signs, dt = random_extensions(chaser, 4, 12)
    got, _ = BatchPropagator(chaser, n_threads=2).propagate(start.copy(), signs, dt, 10,
                                                             case.u_rrt, case.g_rrt)
    want = _reference_extension(chaser, start, signs, dt, 10, case.u_rrt, case.g_rrt)
    # the same arithmetic up to the order of additions in the RK4 sum: equal to rounding
    scale = np.abs(state_vector(want)).max()
    np.testing.assert_allclose(state_vector(got), state_vector(want), rtol=0.0,
                               atol=1e-13 * scale)
    assert np.abs(state_vector(got) - state_vector(start)).max() > 1e-3  # it moved


def test_bang_bang_signs_are_all_distinct() -> None:
    s = bang_bang_signs(3)
    assert s.shape == (8, 3)
    assert np.all(s[0] == 1.0)
    assert len({tuple(r) for r in s}) == 8
    assert set(np.unique(s)) == {-1.0, 1.0}


@pytest.mark.parametrize("name", ["planar", "ur5", "panda"])
def test_inverse_dynamics_inverts_forward_dynamics(request, name: str) -> None:
    chaser = chaser_of(request, name)
    rng = np.random.default_rng(4)
    n = chaser.n_joints
    thetas, dthetas, ddthetas, taus = [], [], [], []
    for _ in range(6):
        theta = rng.uniform(chaser.lower_limits, chaser.upper_limits)
        dtheta = rng.uniform(-1.0, 1.0, n)
        tau = rng.uniform(-2.0, 2.0, n)
        q = chaser.neutral_q(theta)
        v = np.concatenate([zero_momentum_base_velocity(chaser, theta, dtheta), dtheta])
        a = forward_dynamics(chaser, q, v, tau)
        thetas.append(theta), dthetas.append(dtheta), ddthetas.append(a[chaser.nv_base :])
        taus.append(tau)
    out = joint_torques(chaser, np.array(thetas), np.array(dthetas), np.array(ddthetas))
    assert out.shape == (6, n)
    np.testing.assert_allclose(out, np.array(taus), rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("name", ["planar", "ur5", "panda"])
def test_batch_kinematics_matches_pinocchio(request, name: str) -> None:
    chaser = chaser_of(request, name)
    model = chaser.model
    kin = BatchKinematics(model)
    rng = np.random.default_rng(6)
    theta = rng.uniform(chaser.lower_limits, chaser.upper_limits, size=(12, chaser.n_joints))
    frames = [f for f in range(len(model.frames)) if model.frames[f].parentJoint >= 1]
    joint_ids = [int(model.frames[f].parentJoint) for f in frames]
    offsets = np.array([np.array(model.frames[f].placement.translation) for f in frames])
    com = kin.center_of_mass(theta)
    pts = kin.points(theta, joint_ids, offsets)
    assert com.shape == (12, 3) and pts.shape == (12, len(frames), 3)
    data = model.createData()
    for b, th in enumerate(theta):
        q = chaser.neutral_q(th)
        np.testing.assert_allclose(com[b], pin.centerOfMass(model, data, q), rtol=0, atol=1e-12)
        pin.framesForwardKinematics(model, data, q)
        expected = np.array([np.array(data.oMf[f].translation) for f in frames])
        np.testing.assert_allclose(pts[b], expected, rtol=0.0, atol=1e-12)
    # the end effector is among the frames and moves with θ
    ee = frames.index(chaser.ee_frame_id)
    assert np.ptp(pts[:, ee], axis=0).max() > 0.05
