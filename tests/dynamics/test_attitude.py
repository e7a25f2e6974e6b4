"""Attitude helpers: geodesic metric, ZYX Euler ↔ quaternion, sampling in a geodesic ball."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from ffplan.bases.rotations import (
    quat_geodesic,
    quat_multiply,
    quat_to_matrix,
    quat_to_zyx,
    sample_rotations_in_ball,
    wrap_angle,
    zyx_to_quat,
)

# 2·acos(|⟨a, b⟩|) loses precision near 0: a dot product of 1 − ε gives 2·sqrt(2ε) ≈ 3e-8
ACOS_TOL = 1e-7

coord = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
raw_quat = st.tuples(coord, coord, coord, coord).filter(
    lambda t: float(np.linalg.norm(t)) > 0.1
)
quat = raw_quat.map(lambda t: np.asarray(t) / np.linalg.norm(t))
sign = st.sampled_from([-1.0, 1.0])


def true_angle(a: np.ndarray, b: np.ndarray) -> float:
    """Rotation angle of a⁻¹b (scipy, independent of the quaternion formula)."""
    return float((Rotation.from_quat(a).inv() * Rotation.from_quat(b)).magnitude())


@given(quat, quat)
def test_geodesic_is_symmetric_bounded_and_the_rotation_angle(a, b) -> None:
    d = float(quat_geodesic(a, b))
    assert 0.0 <= d <= np.pi + 1e-12
    assert d == float(quat_geodesic(b, a))
    assert abs(d - true_angle(a, b)) <= ACOS_TOL


@given(quat, sign)
def test_geodesic_zero_for_same_rotation_up_to_sign(a, s) -> None:
    assert float(quat_geodesic(a, s * a)) <= ACOS_TOL


@given(quat, st.tuples(coord, coord, coord).filter(lambda t: np.linalg.norm(t) > 0.1),
       st.floats(1e-3, np.pi))
def test_geodesic_positive_for_different_rotations(a, axis, angle) -> None:
    delta = Rotation.from_rotvec(np.asarray(axis) / np.linalg.norm(axis) * angle).as_quat()
    b = quat_multiply(a, delta)
    d = float(quat_geodesic(a, b))
    assert d > 0.0
    assert abs(d - angle) <= 1e-6


@given(quat, quat, quat)
def test_geodesic_triangle_inequality(a, b, c) -> None:
    assert float(quat_geodesic(a, c)) <= float(quat_geodesic(a, b) + quat_geodesic(b, c)) + 2e-7


@given(quat, quat, quat, sign)
def test_geodesic_left_invariant(a, b, c, s) -> None:
    d0 = float(quat_geodesic(a, b))
    d1 = float(quat_geodesic(quat_multiply(c, a), s * quat_multiply(c, b)))
    assert abs(d0 - d1) <= ACOS_TOL


def test_geodesic_batched_matches_pairwise() -> None:
    rng = np.random.default_rng(0)
    a = Rotation.random(20, random_state=rng).as_quat()
    b = Rotation.random(20, random_state=rng).as_quat()
    d = quat_geodesic(a, b)
    assert d.shape == (20,)
    np.testing.assert_allclose(d, [quat_geodesic(x, y) for x, y in zip(a, b, strict=True)])


yaw = st.floats(-np.pi + 1e-6, np.pi - 1e-6)
pitch = st.floats(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3)
roll = st.floats(-np.pi + 1e-6, np.pi - 1e-6)


def rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def ry(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


@given(yaw, pitch, roll)
def test_zyx_round_trip_and_convention(y, p, r) -> None:
    e = np.array([y, p, r])
    q = zyx_to_quat(e)
    assert abs(np.linalg.norm(q) - 1.0) <= 1e-12
    # documented convention R = Rz(yaw)·Ry(pitch)·Rx(roll)
    np.testing.assert_allclose(quat_to_matrix(q), rz(y) @ ry(p) @ rx(r), atol=1e-12)
    back = quat_to_zyx(q)
    # away from gimbal lock the angles come back (conditioning ~ 1/cos(pitch))
    np.testing.assert_allclose(wrap_angle(back - e), 0.0, atol=1e-8 / np.cos(p))


@pytest.mark.filterwarnings("ignore:Gimbal lock detected")
@given(quat)
def test_quat_zyx_quat_round_trip(q) -> None:
    again = zyx_to_quat(quat_to_zyx(q))
    assert float(quat_geodesic(q, again)) <= 1e-6


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), quat, st.floats(0.3, 4.0), st.integers(1, 50))
def test_sample_rotations_in_ball_stays_within_radius(seed, center, radius, count) -> None:
    rng = np.random.default_rng(seed)
    out = sample_rotations_in_ball(rng, center, radius, count)
    assert out.shape == (count, 4)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-12)
    d = quat_geodesic(out, center[None, :])
    assert np.all(d <= radius)
    # also by an independent angle computation
    assert max(true_angle(center, o) for o in out) <= radius + ACOS_TOL


@pytest.mark.parametrize("r", [0.17, 1.0, 3.0])
def test_sample_rotations_in_ball_fills_the_ball(r: float) -> None:
    """Haar-uniform in the ball: P(angle ≤ r/2 | angle ≤ r) = (r/2 − sin(r/2))/(r − sin r)."""
    rng = np.random.default_rng(1)
    center = zyx_to_quat(np.array([0.3, -0.2, 1.0]))
    out = sample_rotations_in_ball(rng, center, r, 4000)
    d = quat_geodesic(out, center[None, :])
    frac = float(np.mean(d <= r / 2))
    expected = (r / 2 - np.sin(r / 2)) / (r - np.sin(r))
    assert abs(frac - expected) < 0.03  # ~5 σ for 4000 samples
    assert d.max() > 0.95 * r
