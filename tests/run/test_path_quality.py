"""The summary's path_quality: what a plan costs against the straight joint path."""

from __future__ import annotations

import numpy as np

from ffplan.run.summarize import path_quality
from ffplan.simulation.certify import ClearanceVerdict, PairMinimum


def _verdict() -> ClearanceVerdict:
    return ClearanceVerdict(True, "", [PairMinimum("panel", 0.02, 0.05, "link_3–panel", 4.0),
                                       PairMinimum("body", 0.02, 0.03, "link_4–body", 7.5)],
                            PairMinimum("self", 0.0, 0.004, "link_2–link_5", 1.0))


def test_the_straight_path_costs_its_own_length():
    theta = np.linspace([0.0, 0.0, 0.0], [0.3, -0.4, 1.2], 101)
    q = path_quality(theta, _verdict())
    assert np.isclose(q.joint_path_length_rad, np.linalg.norm([0.3, -0.4, 1.2]))
    assert q.length_ratio is not None and np.isclose(q.length_ratio, 1.0)
    assert q.largest_joint_excursion_rad < 1e-12


def test_a_detour_is_longer_and_its_excursion_is_the_bulge():
    s = np.linspace(0.0, 1.0, 401)
    theta = np.column_stack([s, 0.5 * np.sin(np.pi * s)])  # joint 2 bulges 0.5 rad out and back
    q = path_quality(theta, _verdict())
    assert q.length_ratio is not None and q.length_ratio > 1.3
    assert np.isclose(q.largest_joint_excursion_rad, 0.5, atol=1e-4)
    # the closest approach is the pair nearest its own clearance: the self pair (4 mm over 0)
    assert q.closest_approach_pair == "link_2–link_5" and q.closest_approach_t_s == 1.0
