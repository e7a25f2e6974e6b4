"""The NN search's bound: each group of the embedding never exceeds its term of eq. 21."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ffplan.dynamics.system import FreeFloatingSystem
from ffplan.planning import _nn_kernel
from ffplan.scenario import load_scenario
from ffplan.scenario.problem import load_problem

SCENARIOS = Path(__file__).resolve().parents[2] / "models" / "scenarios"


@pytest.fixture(scope="module", params=[
    (name, zeta) for name in ("paper_planar", "ur5_capture")
    for zeta in ((0.0, 0.0, 1.0, 1.0), (0.3, 0.5, 2.0, 1.5))])
def system(request) -> FreeFloatingSystem:
    """A bundled planar or 3D system with the paper's ζ or all four terms of eq. 21."""
    name, zeta = request.param
    sc = load_scenario(SCENARIOS / f"{name}.toml").with_overrides(zeta=list(zeta))
    return load_problem(sc).system


def test_group_norms_sum_to_a_lower_bound_of_eq21(system: FreeFloatingSystem) -> None:
    rng = np.random.default_rng(7)
    a, b = system.sample(rng, 2000), system.sample(rng, 2000)
    # near pairs too, where the chord of the attitude is closest to the angle
    b[:1000] = a[:1000] + rng.normal(0.0, 1e-3, size=a[:1000].shape)
    b[:1000, system.n + system.nv:] = a[:1000, system.n + system.nv:]
    ea, eb = system.embed(a), system.embed(b)
    groups = system.embedding.groups
    assert groups is not None and sum(groups) == ea.shape[1]
    cuts = np.cumsum([0, *groups])
    group_sum = sum(np.linalg.norm(ea[:, s:e] - eb[:, s:e], axis=1)
                    for s, e in zip(cuts[:-1], cuts[1:], strict=True))
    d = system.distance(a, b)
    assert np.all(group_sum <= d + 1e-12)
    assert np.all(np.linalg.norm(ea - eb, axis=1) <= group_sum + 1e-12)
    # tight where only joints and rates differ
    assert np.allclose(group_sum[:1000], d[:1000], rtol=1e-9, atol=1e-14)


def test_eq21_from_the_embedding_alone_equals_the_metric(system: FreeFloatingSystem) -> None:
    """The compiled NN computes eq. 21 from embeddings (group kinds); it must be eq. 21."""
    rng = np.random.default_rng(11)
    a, b = system.sample(rng, 3000), system.sample(rng, 3000)
    b[:1000] = a[:1000] + rng.normal(0.0, 1e-6, size=a[:1000].shape)  # near pairs
    if system.kind.n_coords == 1:  # planar: ψ kept (exact wrap), 3D: quaternions renormalised
        b[:1000, system.n + system.nv:] = a[:1000, system.n + system.nv:]
    else:
        q = b[:1000, system.n + system.nv:]
        q /= np.linalg.norm(q, axis=1, keepdims=True)
    spec = system.embedding
    assert spec.groups is not None and spec.kinds is not None
    gstart = np.concatenate([[0], np.cumsum(spec.groups)]).astype(np.int64)
    kinds = _nn_kernel.kind_codes(list(spec.kinds))
    ea = system.embed(a)
    scales = _nn_kernel.group_scales(ea[0], gstart, kinds)
    d_emb = _nn_kernel.pair_distances(ea, system.embed(b), gstart, kinds, scales)
    d = system.distance(a, b)
    assert np.allclose(d_emb, d, rtol=1e-10, atol=1e-12)
    assert d[:1000].max() < 1e-4  # the near pairs are near


@pytest.mark.parametrize("zeta", [(0.0, 0.0, 1.0, 1.0), (0.0, 0.0, 0.0, 2.0)])
def test_the_planar_compiled_metric_and_embedding_are_numpys_bit_for_bit(zeta) -> None:
    """The planner's per-round calls (candidates against their goals; embeddings of states)."""
    sc = load_scenario(SCENARIOS / "paper_planar.toml").with_overrides(zeta=list(zeta))
    system = load_problem(sc).system
    assert system._compiled_metric
    rng = np.random.default_rng(11)
    cand = system.sample(rng, 800).reshape(200, 4, system.dim)
    goals = system.sample(rng, 200)
    cand[..., -1] += rng.normal(0.0, 10.0, size=(200, 4))  # turns beyond ±π
    goals[:4, -1] = [np.pi, -np.pi, 3 * np.pi, 0.0]  # gaps of exactly π: rounding half to even
    cand[:4, :, -1] = 0.0
    cand[4:8, 1] = np.nan  # diverged candidates stay NaN
    got_d, got_e = system.distance(cand, goals[:, None, :]), system.embed(cand[:, 0])
    system._compiled_metric = False  # the NumPy reference
    want_d, want_e = system.distance(cand, goals[:, None, :]), system.embed(cand[:, 0])
    assert got_d.tobytes() == want_d.tobytes() and got_e.tobytes() == want_e.tobytes()


@pytest.mark.parametrize("name", ["paper_planar", "ur5_capture"])
def test_sampled_joints_are_rng_uniforms_numbers(name: str) -> None:
    """The joints are drawn as ``rng.uniform(lower, upper)`` would: the same numbers and the
    same generator state after (the planner's trees depend on both)."""
    system = load_problem(load_scenario(SCENARIOS / f"{name}.toml")).system
    r1, r2 = np.random.default_rng(4), np.random.default_rng(4)
    for count in (1, 16, 33):
        got = system.sample(r1, count)
        want = r2.uniform(system.lower, system.upper, size=(count, system.n))
        r2.uniform(size=(count, system.n))  # the joint rates
        system.kind.sample_ball(r2, system.kind.element(system.attitude_center), 0.1, count)
        r2.uniform(size=(count, system.kind.tangent_dim))  # the base rates
        assert got[:, : system.n].tobytes() == want.tobytes()
    assert r1.random() == r2.random()
