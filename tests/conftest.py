"""Shared fixtures: the bundled chasers, loaded once per session (no visual geometry).

Hypothesis runs derandomized, so CI runs the same examples every time and a failure reproduces;
``HYPOTHESIS_PROFILE=explore pytest`` draws fresh random examples (what a fuzzing session wants).
"""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

from ffplan.robot import load_chaser
from ffplan.robot.chaser import ChaserModel

settings.register_profile("ci", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def planar() -> ChaserModel:
    """The paper's planar 2-DoF chaser (Rybus et al., Tables I–II)."""
    return load_chaser("paper_planar_2dof", load_visuals=False)


@pytest.fixture(scope="session")
def ur5() -> ChaserModel:
    """UR5 on a free-flying satellite (6 arm joints)."""
    return load_chaser("ur5_chaser", load_visuals=False)


@pytest.fixture(scope="session")
def panda() -> ChaserModel:
    """Panda on a free-flying satellite (7 arm joints)."""
    return load_chaser("panda_chaser", load_visuals=False)
