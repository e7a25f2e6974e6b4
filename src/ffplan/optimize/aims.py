"""The optimiser's aims: how far beyond each pair's hard clearance it keeps the path.

The hard clearance of every pair is the scenario's (``scene.pair_margins``) and is what the
continuous proof checks; the optimiser aims a little beyond it at its samples (:func:`aims`),
so that the proof between samples has room. Where the path's fixed ends are closer than that
aim, the aim is lowered into the room they leave (:func:`end_capped`, :class:`SeedAims`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ffplan._types import FloatArray
from ffplan.robot.chaser import ChaserModel
from ffplan.simulation.certify import MotionCertifier
from ffplan.simulation.replay import place_along

if TYPE_CHECKING:
    from ffplan.optimize.steer import SteerOptions
    from ffplan.task import Task

Aims = tuple[FloatArray, FloatArray, FloatArray]  # (aim, accepted, fit floor) per pair, m


def aims(margins: FloatArray, own: FloatArray, o: SteerOptions) -> Aims:
    """(aim, accepted, fit floor) per pair (m): a little beyond each hard clearance.

    Args:
        margins: the hard clearance of every pair (m).
        own: which pairs are self pairs (bool).
        o: the buffers.

    The fit floor is the distance below which a seed's spline fit gets more control points.
    """
    m = np.asarray(margins, dtype=float)
    aim = np.maximum(o.margin_factor * m, m + o.aim_buffer_m)
    accept = 0.5 * (m + aim)
    aim = np.where(own, m + o.self_aim_m, aim)
    accept = np.where(own, m + o.self_accept_m, accept)
    floor = 0.5 * np.where(own, m + o.self_aim_m / o.margin_factor, m)
    return aim, accept, floor


def end_capped(aims: Aims, margins: FloatArray, ends: FloatArray) -> Aims:
    """The aims of :func:`aims`, lowered where the path's fixed ends are closer than them.

    The start and the goal configuration keep every hard clearance (the scenario checks it),
    but either may be closer than the aim beyond it (a stowed arm's links a few millimetres
    apart, a goal a little nearer an obstacle than 1.25 × its clearance). No path can then meet
    the aim at its first or last sample; for such a pair the aim, the accepted distance and the
    fit floor are set inside the room the ends leave (the hard clearance stays what it is and
    is still what the continuous proof checks).

    Args:
        aims: (aim, accept, floor) per pair (m).
        margins: the hard clearance of every pair (m).
        ends: the smaller of each pair's distances at the start and at the goal (m).
    """
    aim, accept, floor = aims
    m = np.asarray(margins, dtype=float)
    room = np.maximum(ends - m, 0.0)
    short = ends < aim
    return (np.where(short, m + 0.9 * room, aim),
            np.where(short, np.minimum(accept, m + 0.8 * room), accept),
            np.where(short, np.minimum(floor, m + 0.5 * room), floor))


class SeedAims:
    """The aims for paths between a start and a goal, capped at their ends (per goal, cached).

    Args:
        chaser: the system.
        certifier: the motion certifier of the scene (its distance queries and hard
            clearances), or None when the scene checks no pairs.
        base: the aims of :func:`aims`.
    """

    def __init__(self, chaser: ChaserModel, certifier: MotionCertifier | None,
                 base: Aims) -> None:
        self.chaser, self.certifier, self.base = chaser, certifier, base
        self._ends: dict[bytes, FloatArray] = {}  # goal joints → the ends' distances

    def __call__(self, target: Task) -> Aims:
        """The aims of a path from the task's start to its goal joints (:func:`end_capped`)."""
        if self.certifier is None:
            return self.base
        key = np.asarray(target.goal_joints, dtype=float).tobytes()
        if key not in self._ends:
            kind = self.chaser.kind
            theta = np.vstack([target.start_joints, target.goal_joints])
            att = np.array([kind.element(target.start_att), kind.element(target.goal_att)])
            q = place_along(self.chaser, self.certifier.kin, theta, att, target.r_cm).q
            # a capture's ends are at t = 0 and t_c (obstacles on the target move)
            t = None if target.capture is None else np.array([0.0, target.capture.t_c])
            self._ends[key] = np.min(self.certifier.distances(q, t), axis=0)
        return end_capped(self.base, self.certifier.margins, self._ends[key])
