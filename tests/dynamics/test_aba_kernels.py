"""The compiled planar articulated-body kernel against Pinocchio's ABA, on random states.

The 2D kernel (a planar chaser whose arm moves in the plane) must give ``pin.aba``'s
accelerations to rounding: measured worst relative differences over these states are 1e-14
(the paper's chaser, the random in-plane trees below); the tests assert 1e-12. Chasers whose
arm leaves the plane, and the 3D arms, are left to Pinocchio.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ffplan.bases import FREE_FLYER, PLANAR
from ffplan.dynamics import _aba_chain, _aba_planar
from ffplan.dynamics.rigid_body import rigid_bodies
from ffplan.robot.chaser import ChaserModel

RTOL = 1e-12


def _random_inertia(rng: np.random.Generator, mass: float) -> pin.Inertia:
    A = rng.normal(size=(3, 3))
    inertia_com = A @ A.T + 0.1 * np.eye(3)  # symmetric positive definite
    return pin.Inertia(mass, rng.uniform(-0.2, 0.2, 3), inertia_com)


def _placement(rng: np.random.Generator, planar: bool) -> pin.SE3:
    if planar:
        psi = rng.uniform(-np.pi, np.pi)
        R = np.array([[np.cos(psi), -np.sin(psi), 0.0], [np.sin(psi), np.cos(psi), 0.0],
                      [0.0, 0.0, 1.0]])
    else:
        R = pin.exp3(rng.normal(size=3))
    return pin.SE3(R, rng.uniform(-0.5, 0.5, 3))


def _tree_chaser(kind: str, joints: list[tuple[int, pin.JointModel]], seed: int,
                 planar_placements: bool) -> ChaserModel:
    """A chaser of the given (parent, joint) list on a random base, random links."""
    rng = np.random.default_rng(seed)
    model = pin.Model()
    base = pin.JointModelPlanar() if kind == "planar" else pin.JointModelFreeFlyer()
    root = model.addJoint(0, base, pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(root, _random_inertia(rng, 50.0), pin.SE3.Identity())
    names = []
    for k, (parent, joint) in enumerate(joints):
        j = model.addJoint(parent, joint, _placement(rng, planar_placements), f"j{k}")
        model.appendBodyToJoint(j, _random_inertia(rng, rng.uniform(0.5, 5.0)),
                                pin.SE3.Identity())
        names.append(f"j{k}")
    model.gravity.linear[:] = 0.0
    return ChaserModel(model, pin.GeometryModel(), pin.GeometryModel(),
                       PLANAR if kind == "planar" else FREE_FLYER, "j0", Path("."), names)


def _in_plane_tree(seed: int) -> ChaserModel:
    """Planar base; revolute about ±z and prismatic in-plane joints, with a branch."""
    return _tree_chaser("planar", [
        (1, pin.JointModelRZ()),
        (2, pin.JointModelRevoluteUnaligned(0.0, 0.0, -1.0)),
        (2, pin.JointModelPrismaticUnaligned(0.6, 0.8, 0.0)),
        (4, pin.JointModelPX()),
        (1, pin.JointModelRZ()),
    ], seed, planar_placements=True)


def _spatial_tree(seed: int) -> ChaserModel:
    """Free-flyer base; every supported joint type, placements turned anyhow, a branch."""
    axis = np.random.default_rng(seed + 100).normal(size=3)
    axis /= np.linalg.norm(axis)
    return _tree_chaser("free-flyer", [
        (1, pin.JointModelRX()),
        (2, pin.JointModelRevoluteUnaligned(*axis)),
        (3, pin.JointModelPZ()),
        (2, pin.JointModelPrismaticUnaligned(*axis[::-1])),
        (1, pin.JointModelRY()),
        (6, pin.JointModelPY()),
    ], seed, planar_placements=False)


def _out_of_plane_tree(seed: int) -> ChaserModel:
    """Planar base with an arm that leaves the plane."""
    return _tree_chaser("planar", [(1, pin.JointModelRZ()), (2, pin.JointModelRX()),
                                   (3, pin.JointModelRY())], seed, planar_placements=False)


def _kernel_acc(chaser: ChaserModel, theta, v, tau) -> np.ndarray:
    rb = rigid_bodies(chaser)
    acc = np.empty(chaser.model.nv)
    _aba_planar.aba(theta, v, tau, acc, rb.parent, rb.joint, rb.planar_frame, rb.inertia3,
                    _aba_planar.workspace(rb.n_bodies))
    return acc


def _worst_relative_error(chaser: ChaserModel, seed: int = 0, states: int = 40) -> float:
    """max |a_kernel − a_pin| / max |a_pin| over random states (θ, v, τ)."""
    rng = np.random.default_rng(seed)
    model, data, nvb = chaser.model, chaser.model.createData(), chaser.nv_base
    worst = 0.0
    for _ in range(states):
        theta = rng.uniform(-np.pi, np.pi, chaser.n_joints)
        v = rng.normal(size=model.nv)
        tau = rng.normal(scale=3.0, size=chaser.n_joints)
        want = pin.aba(model, data, chaser.neutral_q(theta), v,
                       np.concatenate([np.zeros(nvb), tau]))
        got = _kernel_acc(chaser, theta, v, tau)
        worst = max(worst, float(np.abs(got - want).max() / np.abs(want).max()))
    return worst


def test_the_paper_chasers_kernel_equals_pinocchio_aba(planar) -> None:
    assert rigid_bodies(planar).planar  # the paper's arm gets the 2D kernel
    assert _worst_relative_error(planar) < RTOL


@pytest.mark.parametrize("seed", [0, 1])
def test_in_plane_trees_of_every_joint_type_equal_pinocchio_aba(seed: int) -> None:
    in_plane = _in_plane_tree(seed)
    assert rigid_bodies(in_plane).planar
    assert _worst_relative_error(in_plane, seed=seed) < RTOL


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_the_3d_arms_are_left_to_pinocchio(request, name: str) -> None:
    assert not rigid_bodies(request.getfixturevalue(name)).planar


def test_an_arm_out_of_the_plane_is_left_to_pinocchio() -> None:
    """An RX joint on a planar base, or RZ joints whose placements tilt out of the plane."""
    assert not rigid_bodies(_out_of_plane_tree(0)).planar
    tilted = _tree_chaser("planar", [(1, pin.JointModelRZ()), (2, pin.JointModelRZ())], 3,
                          planar_placements=False)
    assert not rigid_bodies(tilted).planar


def test_a_free_flyer_tree_is_left_to_pinocchio() -> None:
    assert not rigid_bodies(_spatial_tree(0)).planar


def _two_link_chain(seed: int) -> ChaserModel:
    """Planar base and two revolute links in series (about +z and −z), random bodies."""
    return _tree_chaser("planar", [(1, pin.JointModelRZ()),
                                   (2, pin.JointModelRevoluteUnaligned(0.0, 0.0, -1.0))],
                        seed, planar_placements=True)


@pytest.mark.parametrize("seed", [None, 0, 1])
def test_the_unrolled_two_link_kernel_is_the_general_one_bit_for_bit(planar, seed) -> None:
    """Same accelerations to the last bit, at rest (zeros of either sign) and anywhere."""
    chaser = planar if seed is None else _two_link_chain(seed)
    rb = rigid_bodies(chaser)
    assert _aba_chain.applies(rb.parent, rb.joint)
    rng = np.random.default_rng(seed)
    got, want = np.empty(5), np.empty(5)
    for k in range(2000):
        theta = rng.uniform(-4.0, 4.0, 2)
        v = rng.normal(size=5) * (k % 3 != 0)  # every third state at rest
        tau = rng.choice([-0.5, 0.5, 0.0, -0.0], size=2) if k % 2 else rng.normal(size=2)
        _aba_chain.aba(theta, v, tau, got, rb.planar_frame, rb.inertia3)
        want = _kernel_acc(chaser, theta, v, tau)
        assert got.tobytes() == want.tobytes(), (theta, v, tau)


def test_the_unrolled_kernel_is_only_for_two_revolute_links_in_series() -> None:
    rb = rigid_bodies(_in_plane_tree(0))
    assert not _aba_chain.applies(rb.parent, rb.joint)


def test_two_link_rows_in_lock_step_are_the_general_rows_bit_for_bit(planar) -> None:
    """The eight-lane integrator of the paper's arm against the general kernel row by row."""
    from ffplan.dynamics import _rk4_rows

    rb = rigid_bodies(planar)
    bodies = (rb.parent, rb.joint, rb.planar_frame, rb.inertia3)
    rng = np.random.default_rng(3)
    rows = 13  # a block and a padded one
    x = np.zeros((rows, 8))
    x[:, :2] = rng.uniform(-3.0, 3.0, (rows, 2))
    x[:, 2:7] = rng.normal(size=(rows, 5)) * (np.arange(rows) % 4 != 0)[:, None]  # some at rest
    x[:, 7] = rng.uniform(-1.0, 1.0, rows)
    h = np.where(rng.random(rows) < 0.5, 0.01, -0.01)
    tau = rng.choice([-0.5, 0.5], size=(rows, 2))
    damp = np.sign(h) * -5.0
    got, got_hist = np.empty_like(x), np.empty((rows, 10, 8))
    _rk4_rows.propagate(x, h, tau, damp, 10, bodies, got, got_hist, True)
    want, want_hist = np.empty_like(x), np.empty((rows, 10, 8))
    scratch = _rk4_rows._scratch(8, 2, rb.n_bodies)  # the general kernel's workspace
    for b in range(rows):
        _rk4_rows._row(b, x, h, tau, damp, 10, bodies, want, want_hist, True, scratch)
    assert got.tobytes() == want.tobytes() and got_hist.tobytes() == want_hist.tobytes()
