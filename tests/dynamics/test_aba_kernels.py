"""The compiled articulated-body kernels against Pinocchio's ABA, on random states.

Both kernels (2D for a planar chaser whose arm moves in the plane, 6D otherwise) must give
``pin.aba``'s accelerations to rounding: measured worst relative differences over these states
are 1e-14 (planar, UR5, Panda, the random trees below); the tests assert 1e-12.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ffplan.bases import FREE_FLYER, PLANAR
from ffplan.dynamics import _aba_planar, _aba_spatial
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
    """Planar base with an arm that leaves the plane: the 6D kernel on a planar root."""
    return _tree_chaser("planar", [(1, pin.JointModelRZ()), (2, pin.JointModelRX()),
                                   (3, pin.JointModelRY())], seed, planar_placements=False)


def _kernel_acc(chaser: ChaserModel, theta, v, tau, spatial: bool) -> np.ndarray:
    rb = rigid_bodies(chaser)
    acc = np.empty(chaser.model.nv)
    if spatial:
        _aba_spatial.aba(theta, v, tau, acc, rb.parent, rb.joint, rb.rotation,
                         rb.translation, rb.axis, rb.inertia6, chaser.nv_base,
                         _aba_spatial.workspace(rb.n_bodies))
    else:
        _aba_planar.aba(theta, v, tau, acc, rb.parent, rb.joint, rb.planar_frame,
                        rb.inertia3, _aba_planar.workspace(rb.n_bodies))
    return acc


def _worst_relative_error(chaser: ChaserModel, spatial: bool, seed: int = 0,
                          states: int = 40) -> float:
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
        got = _kernel_acc(chaser, theta, v, tau, spatial)
        worst = max(worst, float(np.abs(got - want).max() / np.abs(want).max()))
    return worst


@pytest.mark.parametrize("name", ["planar", "ur5", "panda"])
def test_the_bundled_chasers_kernel_equals_pinocchio_aba(request, name: str) -> None:
    chaser = request.getfixturevalue(name)
    spatial = name != "planar"
    assert rigid_bodies(chaser).planar is not spatial  # the planar arm gets the 2D kernel
    assert _worst_relative_error(chaser, spatial) < RTOL


def test_the_6d_kernel_on_a_planar_root_equals_pinocchio_aba(planar) -> None:
    assert _worst_relative_error(planar, spatial=True) < RTOL


@pytest.mark.parametrize("seed", [0, 1])
def test_trees_of_every_joint_type_equal_pinocchio_aba(seed: int) -> None:
    in_plane, spatial, leaves = _in_plane_tree(seed), _spatial_tree(seed), \
        _out_of_plane_tree(seed)
    assert rigid_bodies(in_plane).planar
    assert not rigid_bodies(spatial).planar
    assert not rigid_bodies(leaves).planar  # an RX joint on a planar base: 6D
    assert _worst_relative_error(in_plane, spatial=False, seed=seed) < RTOL
    assert _worst_relative_error(in_plane, spatial=True, seed=seed) < RTOL
    assert _worst_relative_error(spatial, spatial=True, seed=seed) < RTOL
    assert _worst_relative_error(leaves, spatial=True, seed=seed) < RTOL



def test_a_tilted_placement_is_not_planar() -> None:
    """An RZ arm whose placements are turned out of the plane is given the 6D kernel."""
    tilted = _tree_chaser("planar", [(1, pin.JointModelRZ()), (2, pin.JointModelRZ())], 3,
                          planar_placements=False)
    assert not rigid_bodies(tilted).planar
    assert _worst_relative_error(tilted, spatial=True) < RTOL
