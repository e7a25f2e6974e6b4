"""The NN search's bound: each group of the embedding never exceeds its term of eq. 21."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ffplan.pipeline import load_problem
from ffplan.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "models" / "scenarios"


@pytest.mark.parametrize("name", ["paper_planar", "ur5_capture"])
@pytest.mark.parametrize("zeta", [(0.0, 0.0, 1.0, 1.0), (0.3, 0.5, 2.0, 1.5)])
def test_group_norms_sum_to_a_lower_bound_of_eq21(name, zeta) -> None:
    sc = load_scenario(SCENARIOS / f"{name}.toml").with_overrides(zeta=list(zeta))
    system = load_problem(sc).system
    rng = np.random.default_rng(7)
    a, b = system.sample(rng, 2000), system.sample(rng, 2000)
    # near pairs too, where the chord of the attitude is closest to the angle
    b[:1000] = a[:1000] + rng.normal(0.0, 1e-3, size=a[:1000].shape)
    b[:1000, system.n + system.nv:] = a[:1000, system.n + system.nv:]
    ea, eb = system.embed(a), system.embed(b)
    groups = system.embed_groups
    assert sum(groups) == ea.shape[1]
    cuts = np.cumsum([0, *groups])
    group_sum = sum(np.linalg.norm(ea[:, s:e] - eb[:, s:e], axis=1)
                    for s, e in zip(cuts[:-1], cuts[1:], strict=True))
    d = system.distance(a, b)
    assert np.all(group_sum <= d + 1e-12)
    assert np.all(np.linalg.norm(ea - eb, axis=1) <= group_sum + 1e-12)
    # tight where only joints and rates differ
    assert np.allclose(group_sum[:1000], d[:1000], rtol=1e-9, atol=1e-14)
