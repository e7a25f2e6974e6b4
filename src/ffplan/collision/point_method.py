"""The paper's point method (Algorithm 3): points along each link inside a box obstacle.

Each link is the segment from its joint to the next joint (the last one to the end effector),
divided into h_RRT equal sections; the points r_L = r_Lb + (r_Le − r_Lb)·j/h_RRT, j = 1…h_RRT
(eq. 24) are tested against every box with the dot-product conditions of eq. 25. Kept for
parity with the paper: with h_RRT = 10 on 0.6 m links the points are 6 cm apart and a link can
cut into a 10 cm obstacle between them. The default checker is coal (:mod:`scene`).
"""

from __future__ import annotations

import numpy as np

from ffplan._types import BoolArray, FloatArray
from ffplan.collision.obstacles import Obstacle


def box_frames(obstacles: list[Obstacle]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Corner r_O1 and edge vectors v12, v14, v15 (Alg. 3 l. 1–4) of every box, stacked."""
    corners, edges = [], []
    for ob in obstacles:
        if ob.shape != "box" or ob.size is None:
            raise ValueError(
                f"the point method (Algorithm 3) handles boxes only; '{ob.name}' is a {ob.shape}"
            )
        R = ob.rotation
        half = 0.5 * np.asarray(ob.size, dtype=float)
        r_o1 = np.asarray(ob.center) - R @ half
        corners.append(r_o1)
        edges.append((R * np.asarray(ob.size, dtype=float)[None, :]).T)  # rows v12, v14, v15
    c = np.array(corners).reshape(-1, 3)
    e = np.array(edges).reshape(-1, 3, 3)
    return c, e, np.einsum("oij,oij->oi", e, e)


def points_in_boxes(
    points: FloatArray, corners: FloatArray, edges: FloatArray, edge_sq: FloatArray,
    workspace_dim: int = 3
) -> BoolArray:
    """Whether any point of each batch row lies inside any box (eq. 25).

    Args:
        points: (B, P, 3) link points in CS_ine.
        corners: box corners, from :func:`box_frames`.
        edges: box edge vectors, from :func:`box_frames`.
        edge_sq: squared edge lengths, from :func:`box_frames`.
        workspace_dim: box edges tested: 2 in the plane z = 0 (the box is a rectangle there,
            the first two edges), 3 in space.

    Returns:
        (B,) True where some point is inside some box.
    """
    v1l = points[:, :, None, :] - corners[None, None, :, :]  # (B, P, O, 3)
    proj = np.einsum("bpoj,okj->bpok", v1l, edges)  # (B, P, O, 3)
    k = workspace_dim
    inside = np.all((proj[..., :k] > 0.0) & (proj[..., :k] < edge_sq[None, None, :, :k]), axis=-1)
    return np.asarray(inside.any(axis=(1, 2)))


def link_points(joints: FloatArray, h_rrt: int) -> FloatArray:
    """Points j/h_RRT along each segment between consecutive chain points (eq. 24).

    Args:
        joints: (B, n+1, 3) positions r_J1 … r_Jn, r_ee.
        h_rrt: sections per link.

    Returns:
        (B, n·h_RRT, 3) points.
    """
    fractions = np.arange(1, h_rrt + 1) / h_rrt
    start, end = joints[:, :-1, None, :], joints[:, 1:, None, :]
    pts = start + (end - start) * fractions[None, None, :, None]
    return pts.reshape(joints.shape[0], -1, 3)
