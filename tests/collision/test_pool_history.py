"""A configuration's collision verdict does not depend on what the scene checked before it.

Pinocchio's geometry data warm-start GJK from the previous query of each pair (the request's
cached guess). In a thread pool, which configurations a thread's data saw before depends on how
a batch is split over the threads, and near a margin the warm start changed the verdict: the
paper's trees differed on one thread and on two (n_AB 17999 against 17996 at 20,000 per tree).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ffplan.scenario import load_scenario
from ffplan.scenario.problem import load_problem

PAPER = Path(__file__).resolve().parents[2] / "models/scenarios/paper_planar.toml"

#: a paper scenario configuration (base x, y, cos ψ, sin ψ, θ1, θ2) whose verdict differed on
#: one thread and on two when planning seed 1 at 20,000 per tree: 0.0049995 m from the
#: obstacle, against its margin of 0.005 m
NEAR = [-0.015408557761118609, 0.005189023735612881, 0.906615736497534, 0.4219572328270177,
        -0.576184155812214, 1.1540451522274953]


@pytest.fixture(scope="module")
def paper():
    return load_problem(load_scenario(PAPER), n_threads=1)


def test_the_configuration_sits_just_inside_the_margin(paper):
    scene = paper.scene
    distance = min(d for _, _, d, _, _ in scene.pair_distances(np.array(NEAR)))
    assert 0.0 < scene.pair_margins.max() - distance < 1e-6


def test_a_verdict_near_the_margin_does_not_depend_on_the_last_query(paper):
    scene = paper.scene
    near = np.array(NEAR)[None]
    assert bool(scene.collides(near, with_margin=True)[0])  # inside the margin
    assert not bool(scene.collides(near)[0])  # but clear of the obstacle
    # what earlier queries leave behind: each pair's cached GJK guess, in the pools' data
    # (with the warm start, 4 of these 200 directions turned the verdict to "free")
    rng = np.random.default_rng(0)
    for _ in range(200):
        guess = rng.normal(size=3)
        for pool in (scene.pool, scene.margin_pool):
            for data in pool.getGeometryDatas():
                for req in data.collisionRequests:
                    req.cached_gjk_guess = guess
        assert bool(scene.collides(near, with_margin=True)[0])
        assert not bool(scene.collides(near)[0])
