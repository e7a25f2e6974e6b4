"""The base kinds as groups: exp/log, residuals, geodesics, sampling, embedding, eq. 18."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ffplan.bases import FREE_FLYER, PLANAR, BaseKind, base_kind
from ffplan.errors import ModelError
from ffplan.robot.chaser import ChaserModel

KINDS = [PLANAR, FREE_FLYER]


def _random(kind: BaseKind, rng: np.random.Generator, count: int) -> np.ndarray:
    return kind.sample_ball(rng, kind.identity(), np.pi, count)


def _angle(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """Rotation angle of Ra⁻¹·Rb from the trace (an independent geodesic)."""
    c = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_exp_log_residual_and_between_are_the_group_laws(kind: BaseKind) -> None:
    rng = np.random.default_rng(3)
    for a, b in zip(_random(kind, rng, 20), _random(kind, rng, 20), strict=True):
        Ra, Rb = kind.matrix(a), kind.matrix(b)
        np.testing.assert_allclose(kind.matrix(kind.exp(kind.log(a))), Ra, atol=1e-12)
        # residual(g, goal) = log(R_goal⁻¹·R): the goal turned by it is g
        r = kind.residual(b, a)
        np.testing.assert_allclose(Ra @ kind.matrix(kind.exp(r)), Rb, atol=1e-12)
        np.testing.assert_allclose(Ra @ kind.matrix(kind.exp(kind.between(a, b))), Rb,
                                   atol=1e-12)
        d = float(kind.distance(a, b))
        assert d == pytest.approx(_angle(Ra, Rb), abs=1e-7)
        assert kind.error_deg(b, a) == pytest.approx(np.rad2deg(np.linalg.norm(r)), abs=1e-9)
        b = kind.unwrap_near(b, a)  # a planar motion's goal is the turn nearest the start's
        m = kind.midpoint(a, b)
        assert float(kind.distance(a, m)) == pytest.approx(d / 2, abs=1e-9)
        assert float(kind.distance(m, b)) == pytest.approx(d / 2, abs=1e-9)
        # the embedding's chord never exceeds the geodesic (exact nearest neighbours)
        assert np.linalg.norm(kind.embed(a) - kind.embed(b)) <= d + 1e-12


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_samples_stay_in_their_ball_and_fill_it(kind: BaseKind) -> None:
    rng = np.random.default_rng(5)
    center = _random(kind, rng, 1)[0]
    g = kind.sample_ball(rng, center, 0.4, 4000)
    d = kind.distance(g, center)
    assert np.all(d <= 0.4 + 1e-12)
    assert np.max(d) > 0.39
    if kind is FREE_FLYER:  # Haar measure: the angle's density ∝ 1 − cos ω, its mean > r/2
        assert np.mean(d) > 0.55 * 0.4
    else:  # uniform on [−r, r]
        assert abs(np.mean(d) - 0.2) < 0.01


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_interface_and_root_coordinates_round_trip(kind: BaseKind) -> None:
    rng = np.random.default_rng(7)
    for g in _random(kind, rng, 10):
        back = kind.io.from_interface(kind.io.to_interface(g))
        assert float(kind.distance(back, g)) < 1e-12
        p = rng.normal(size=3)
        p[kind.workspace_dim :] = 0.0  # a planar base stays in z = 0
        q = np.concatenate([kind.layout.root_q(p, g), np.zeros(2)])
        p2, g2 = kind.layout.split_q(q)
        np.testing.assert_allclose(p2, p, atol=1e-15)
        assert float(kind.distance(g2, g)) < 1e-12
        np.testing.assert_allclose(kind.element(kind.coords(g)), g)
    assert float(PLANAR.unwrap_near(np.asarray(0.1), np.asarray(4 * np.pi))) == \
        pytest.approx(0.1 + 4 * np.pi)


@pytest.mark.parametrize("name", ["planar", "ur5"])
def test_configuration_keeps_the_system_com_where_it_is(request, name: str) -> None:
    """Eq. 18: the satellite frame is placed so that the system CoM sits at r_cm."""
    chaser: ChaserModel = request.getfixturevalue(name)
    kind = chaser.kind
    rng = np.random.default_rng(11)
    r_cm = np.array([0.3, -0.2, 0.1])
    r_cm[kind.workspace_dim :] = 0.0
    for _ in range(5):
        theta = rng.uniform(np.maximum(chaser.lower_limits, -2), np.minimum(chaser.upper_limits, 2))
        g = _random(kind, rng, 1)[0]
        q = kind.layout.configuration(chaser.model, theta, g, r_cm)
        com = pin.centerOfMass(chaser.model, chaser.model.createData(), q)
        np.testing.assert_allclose(np.asarray(com), r_cm, atol=1e-12)
        assert float(kind.distance(kind.layout.split_q(q)[1], g)) < 1e-12


def test_kinds_by_name() -> None:
    assert base_kind("planar") is PLANAR and base_kind(FREE_FLYER) is FREE_FLYER
    with pytest.raises(ModelError, match="unknown base kind 'floating'; valid: planar, free-flyer"):
        base_kind("floating")
