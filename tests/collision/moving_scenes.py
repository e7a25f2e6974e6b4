"""A knob on a spinning target that sweeps past a chaser held still (tests of moving obstacles).

The target spins about z at ``RATE`` rad/s about its CoM; the knob (a sphere, a disc in the
plane) sits ``ARM_M`` from the CoM. At t = 0 it is ``LEAD_RAD`` before the point S it passes at
T/2, and at T = 2·LEAD_RAD/RATE as far after it: S is the centre of a link's bounding box at the
held joints, shifted by ``offset``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffplan.collision import PLANAR_PRISM_HEIGHT, CollisionOptions, CollisionScene, Obstacle
from ffplan.robot.chaser import ChaserModel
from ffplan.simulation.replay import ReplayResult, replay_joint_path
from ffplan.target import TargetMotion

RATE, ARM_M, LEAD_RAD = 0.1, 0.5, 1.0
#: the time the knob passes S (s), and the end of the sweep
T_PASS = LEAD_RAD / RATE
T_END = 2.0 * T_PASS

#: the UR5's joints with the tool held out; the planar arm's elbow bent
UR5_REACH = np.array([0.037, -1.18, -1.318, -2.215, -1.571, 1.534])
PLANAR_BENT = np.array([0.5, 1.0])


@dataclass(frozen=True)
class Sweep:
    """The scene, the held joints (2 rows) and their replay."""

    scene: CollisionScene
    theta: np.ndarray
    rows: ReplayResult


def link_centre(chaser: ChaserModel, q: np.ndarray, link: str) -> np.ndarray:
    """World centre of the bounding box of a link's collision geometry at configuration q."""
    gm = chaser.collision_model
    data, gdata = chaser.model.createData(), gm.createData()
    pin.updateGeometryPlacements(chaser.model, data, gm, gdata, q)
    k = [go.name for go in gm.geometryObjects].index(link)
    geom = gm.geometryObjects[k].geometry
    geom.computeLocalAABB()
    return np.asarray(gdata.oMg[k].act(np.asarray(geom.aabb_center, dtype=float)))


def sweep(chaser: ChaserModel, theta: np.ndarray, link: str, offset: tuple[float, ...],
          radius_m: float, margin_m: float = 0.01, still: list[Obstacle] | None = None) -> Sweep:
    """The knob's sweep past ``link`` (module docstring), with obstacles ``still`` fixed."""
    held = np.vstack([theta, theta])
    rows = replay_joint_path(chaser, held, chaser.kind.identity(), np.zeros(3))
    S = link_centre(chaser, rows.q[0], link) + np.asarray(offset, dtype=float)
    motion = TargetMotion(S - np.array([ARM_M, 0.0, 0.0]), np.eye(3), np.array([0.0, 0.0, RATE]))
    body = ARM_M * np.array([np.cos(LEAD_RAD), -np.sin(LEAD_RAD), 0.0])  # angle −LEAD at t = 0
    planar = chaser.kind.turn_axis is not None
    knob = Obstacle("sphere", body, np.zeros(3), radius=radius_m, name="knob", on_target=True,
                    prism_height_m=PLANAR_PRISM_HEIGHT if planar else None)
    scene = CollisionScene(chaser, [knob, *(still or [])], CollisionOptions(margin_m=margin_m),
                           target=motion)
    return Sweep(scene, held, rows)
