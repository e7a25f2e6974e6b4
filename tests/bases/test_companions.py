"""The kind's attitude along a path (RK4 on the group) and its layout, interface and policy."""

from __future__ import annotations

import numpy as np
import pytest

from ffplan.bases import FREE_FLYER, PLANAR, BaseKind

KINDS = [PLANAR, FREE_FLYER]


def _start(kind: BaseKind) -> np.ndarray:
    return kind.exp(np.full(kind.tangent_dim, 0.4))


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_rk4_of_a_constant_rate_is_the_exponential_to_fourth_order(kind: BaseKind) -> None:
    """ġ = g·ω̂ with ω constant ends at g0·exp(ω); halving the segments cuts the error ~16×."""
    omega = np.array([0.5, -0.7, 0.4])[: kind.tangent_dim] + 0.4
    g0 = _start(kind)
    exact = kind.matrix(g0) @ kind.matrix(kind.exp(omega))
    errors = []
    for segments in (4, 8):
        w = np.tile(omega / segments, (segments, 1))
        g = kind.rk4_along(g0, w, w, w)
        assert g.shape[0] == segments + 1
        errors.append(float(np.abs(kind.matrix(g[-1]) - exact).max()))
    if kind.turn_axis is not None:  # rotations about one axis commute, the turns add up: exact
        assert errors[1] < 1e-14
    else:
        assert 10.0 < errors[0] / errors[1] < 40.0


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_rk4_end_and_step_agree_with_the_samples_along(kind: BaseKind) -> None:
    rng = np.random.default_rng(3)
    d = kind.tangent_dim
    w0, wh, w1 = (rng.normal(scale=0.2, size=(3, 9, d)) for _ in range(3))
    g0 = _start(kind)
    ends = kind.rk4_end(g0, w0, wh, w1)
    for p in range(3):
        along = kind.rk4_along(g0, w0[p], wh[p], w1[p])
        assert float(kind.distance(ends[p], along[-1])) < 1e-12
        stepped = kind.rk4_step(along[:-1], w0[p], wh[p], w1[p])
        assert float(np.max(kind.distance(stepped, along[1:]))) < 1e-12


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_the_turn_axis_is_the_one_axis_the_attitude_keeps(kind: BaseKind) -> None:
    R = kind.matrix(_start(kind))
    fixed = [a for a in range(3) if np.allclose(R[:, a], np.eye(3)[a])]
    assert fixed == ([] if kind.turn_axis is None else [kind.turn_axis])
    axes = list(range(3))[kind.rotation_axes]
    assert len(axes) == kind.tangent_dim
    assert axes == (list(range(3)) if kind.turn_axis is None else [kind.turn_axis])


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_the_layout_is_pinocchios_root_joint(kind: BaseKind) -> None:
    layout = kind.layout
    joint = layout.root_joint()
    assert (joint.nq, joint.nv) == (layout.nq, layout.nv)
    assert len(range(layout.nv)[layout.omega_rows]) == kind.tangent_dim
    rotation_rows = list(range(6))[layout.angular_momentum_rows]
    assert rotation_rows == [3 + a for a in list(range(3))[kind.rotation_axes]]
    assert set(rotation_rows) <= set(layout.momentum_rows) and len(layout.momentum_rows) == \
        layout.nv
    assert layout.planar_root == (joint.shortname() == "JointModelPlanar")


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_the_interface_sizes_match_the_group(kind: BaseKind) -> None:
    io = kind.io
    g = np.stack([_start(kind), kind.identity(), kind.exp(np.full(kind.tangent_dim, -1.0))])
    assert io.interface_values(g).shape == (3, io.n_interface)
    assert io.csv_values(g).shape == (3, len(io.csv_columns()))
    assert kind.element(io.csv_values(g)).shape == g.shape
    assert len(io.axis_names) == kind.workspace_dim
    assert io.in_plane == (kind.turn_axis is not None)
    assert len(io.attitude_labels) == io.n_interface
    # a goal 2π + 0.1 away: where an attitude counts turns, the turn nearest the start is
    # planned for (a scenario asks for the one written with base_attitude_unwrapped)
    start = io.to_interface(kind.identity())
    goal = np.asarray(start) + np.r_[2 * np.pi + 0.1, np.zeros(io.n_interface - 1)]
    planned = io.goal_interface(goal, np.asarray(start))
    assert float(kind.distance(io.from_interface(planned), io.from_interface(goal))) < 1e-12
    if io.counts_turns:
        assert planned[0] == pytest.approx(start[0] + 0.1)
    else:
        np.testing.assert_array_equal(planned, goal)


def test_policies_differ_where_the_kinds_do() -> None:
    assert PLANAR.policy.self_collision_default is False  # planar links overlap by design
    assert FREE_FLYER.policy.self_collision_default is True


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_compose_and_inverse_are_the_products_of_rotation_matrices(kind: BaseKind) -> None:
    rng = np.random.default_rng(5)
    a, b, c = (kind.sample_ball(rng, kind.identity(), np.pi, 6) for _ in range(3))
    np.testing.assert_allclose(kind.matrix(kind.compose(a, b)),
                               kind.matrix(a) @ kind.matrix(b), atol=1e-13)
    np.testing.assert_allclose(kind.matrix(kind.compose(kind.compose(a, b), c)),
                               kind.matrix(kind.compose(a, kind.compose(b, c))), atol=1e-13)
    assert float(np.max(kind.distance(kind.compose(a, kind.inverse(a)), kind.identity()))) \
        < 1e-12
    for x, y in zip(a, b, strict=True):  # the residual is the log of goal⁻¹·g
        xi = kind.residual(x, y)
        assert float(kind.distance(kind.compose(y, kind.exp(xi)), x)) < 1e-12
