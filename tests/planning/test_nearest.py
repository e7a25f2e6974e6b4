import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ffplan.planning.nearest import NearestNeighbors, NearestOptions


def _metric(a, b):
    # a planar eq. 21: |wrap(Δψ)| + ‖Δθ‖ on states [θ1, θ2, ψ]
    dpsi = a[..., 2] - b[..., 2]
    dpsi = np.abs(dpsi - 2 * np.pi * np.round(dpsi / (2 * np.pi)))
    return np.linalg.norm(a[..., :2] - b[..., :2], axis=-1) + dpsi


def _embed(s):
    # groups: θ (2 coordinates), the attitude chord (2)
    return np.concatenate([s[..., :2], np.cos(s[..., 2:3]), np.sin(s[..., 2:3])], axis=-1)


def _brute(pts, queries):
    d = _metric(pts[None, :, :], queries[:, None, :])
    return d.argmin(axis=1), d.min(axis=1)


# the NumPy path (a metric callable, with the Euclidean or the product-box bound) and the
# compiled path (the metric from the embedding: group kinds)
_PATHS = [(None, None), ([2, 2], None), ([2, 2], ["euclidean", "circle"])]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 3000), st.floats(0.1, 4.0),
       st.sampled_from(_PATHS), st.integers(1, 40))
def test_nearest_equals_brute_force(seed, n, spread, path, leaf_size):
    rng = np.random.default_rng(seed)
    groups, kinds = path
    nn = NearestNeighbors(3, _metric, _embed, groups, kinds,
                          NearestOptions(leaf_size=leaf_size, buffer_size=50))
    pts = rng.uniform(-spread, spread, size=(n, 3))
    for chunk in np.array_split(pts, 9):
        if len(chunk):
            nn.add(chunk)
            # queries far outside the cloud and inside it
            queries = np.concatenate([rng.uniform(-3 * spread, 3 * spread, size=(20, 3)),
                                      nn.states[: nn.size][rng.integers(0, nn.size, 10)]
                                      + rng.normal(0, 0.01 * spread, size=(10, 3))])
            b_idx, b_d = _brute(nn.states[: nn.size], queries)
            # with and without hints (any stored index, or -1 for none): the same answer
            hint = rng.integers(-1, nn.size, len(queries))
            for idx, d in (nn.nearest(queries), nn.nearest(queries, hint)):
                assert np.allclose(d, b_d, atol=1e-12)
                assert np.allclose(_metric(nn.states[idx], queries), d, atol=1e-12)


@pytest.mark.parametrize("kinds", [None, ["euclidean", "circle"]])
@pytest.mark.parametrize("leaf_size", [1, 8])
def test_ties_go_to_the_lowest_index_like_argmin(kinds, leaf_size):
    rng = np.random.default_rng(3)
    base = rng.uniform(-1, 1, size=(200, 3))
    pts = np.concatenate([base, base, base])  # every point three times
    nn = NearestNeighbors(3, _metric, _embed, [2, 2], kinds,
                          NearestOptions(leaf_size=leaf_size, buffer_size=64))
    for chunk in np.array_split(pts, 13):
        nn.add(chunk)
    queries = rng.uniform(-1.5, 1.5, size=(50, 3))
    idx, d = nn.nearest(queries)
    b_idx, b_d = _brute(pts, queries)
    assert np.array_equal(idx, b_idx)
    if kinds is None:
        assert np.array_equal(d, b_d)  # the same metric, the same numbers
    else:  # eq. 21 evaluated from the embeddings: equal to rounding
        assert np.allclose(d, b_d, rtol=1e-13, atol=1e-15)


def test_kinds_need_one_group_each_and_known_names():
    with pytest.raises(ValueError, match="one group size each"):
        NearestNeighbors(3, _metric, _embed, [4], ["euclidean", "circle"])
    with pytest.raises(ValueError, match="unknown embedding group kind 'sphere'"):
        NearestNeighbors(3, _metric, _embed, [2, 2], ["euclidean", "sphere"])


def test_groups_must_cover_the_embedding():
    nn = NearestNeighbors(3, _metric, _embed, [2, 1])
    with pytest.raises(ValueError, match="do not add up"):
        nn.add(np.zeros((1, 3)))


def test_embedding_groups_are_lower_bounds():
    rng = np.random.default_rng(0)
    a = rng.uniform(-4, 4, size=(1000, 3))
    b = rng.uniform(-4, 4, size=(1000, 3))
    ea, eb = _embed(a), _embed(b)
    group_sum = np.linalg.norm(ea[:, :2] - eb[:, :2], axis=1) + np.linalg.norm(
        ea[:, 2:] - eb[:, 2:], axis=1)
    assert np.all(np.linalg.norm(ea - eb, axis=1) <= group_sum + 1e-12)
    assert np.all(group_sum <= _metric(a, b) + 1e-12)
