import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ffplan.planning.nearest import NearestNeighbors


def _metric(a, b):
    # a planar eq. 21: |wrap(Δψ)| + ‖Δθ‖ on states [θ1, θ2, ψ]
    dpsi = a[..., 2] - b[..., 2]
    dpsi = np.abs(dpsi - 2 * np.pi * np.round(dpsi / (2 * np.pi)))
    return np.linalg.norm(a[..., :2] - b[..., :2], axis=-1) + dpsi


def _embed(s):
    return np.concatenate([s[..., :2], np.cos(s[..., 2:3]), np.sin(s[..., 2:3])], axis=-1)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 3000), st.floats(0.1, 4.0))
def test_nearest_equals_brute_force(seed, n, spread):
    rng = np.random.default_rng(seed)
    nn = NearestNeighbors(3, _metric, _embed, min_buffer=64)
    pts = rng.uniform(-spread, spread, size=(n, 3))
    for chunk in np.array_split(pts, 7):
        if len(chunk):
            nn.add(chunk)
    queries = rng.uniform(-2 * spread, 2 * spread, size=(40, 3))
    idx, d = nn.nearest(queries)
    brute = _metric(pts[None, :, :], queries[:, None, :])
    assert np.allclose(d, brute.min(axis=1), atol=1e-12)
    assert np.allclose(_metric(pts[idx], queries), d)


def test_embedding_is_a_lower_bound():
    rng = np.random.default_rng(0)
    a = rng.uniform(-4, 4, size=(1000, 3))
    b = rng.uniform(-4, 4, size=(1000, 3))
    assert np.all(np.linalg.norm(_embed(a) - _embed(b), axis=1) <= _metric(a, b) + 1e-12)
