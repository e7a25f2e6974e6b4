"""The moving target of a capture run in the Meshcat replay: its obstacles and its grasp frame.

A run with a ``[target]`` adds these nodes under ``ffplan`` (runs without one add none):

- ``obstacles/NN_name`` of the obstacles with ``on = "target"``: at every animation frame
  where the target's motion carries them at that frame's trajectory time, pose(t)·placement
  (the collision scene's placement, :mod:`ffplan.collision.moving`); the still obstacles stay;
- ``target/body_frame``: a triad on the target's body frame (at its CoM), animated;
- ``target/grasp_frame``: a triad on the grasp frame, animated; at t_c the end effector meets
  its origin (and, when the capture matches the attitude, its axes);
- ``target/grasp_trace``: the path of the grasp frame's origin over the motion.

The poses come from the run's own :class:`~ffplan.target.TargetMotion` (``RunData.capture``,
built from scenario.toml as the planner built it).
"""

from __future__ import annotations

from dataclasses import dataclass

import meshcat
import meshcat.geometry as mg
import numpy as np

from ffplan._types import FloatArray
from ffplan.collision.obstacles import Obstacle
from ffplan.target import TargetMotion
from ffplan.viz.run_data import RunData

#: colour of the grasp frame's path (the goal marker's green)
GRASP_TRACE_COLOR = 0x22DD55


def obstacle_node(k: int, ob: Obstacle) -> str:
    """The node of the k-th (0-based) obstacle under ``ffplan``."""
    return f"obstacles/{k + 1:02d}_{ob.name}"


@dataclass(frozen=True)
class TargetNodes:
    """The replay's nodes fixed in the moving target, and their poses in its body frame.

    Attributes:
        motion: the target's motion (CS_ine).
        paths: the nodes, under ``ffplan`` (``obstacles/02_target_body``, ``target/...``).
        body_poses: (K, 4, 4) the nodes' poses in the target's body frame (m; no mesh scale).
    """

    motion: TargetMotion
    paths: tuple[str, ...]
    body_poses: FloatArray

    def poses(self, t: FloatArray) -> FloatArray:
        """(T, K, 4, 4) the nodes' poses in CS_ine at the times t (T,), s."""
        p, R = self.motion.pose(np.asarray(t, dtype=float))
        pose = np.broadcast_to(np.eye(4), (p.shape[0], 4, 4)).copy()
        pose[:, :3, :3], pose[:, :3, 3] = R, p
        return np.asarray(pose[:, None] @ self.body_poses[None])

    def pose_of(self, path: str, t: float) -> FloatArray:
        """(4, 4) the pose in CS_ine of the node ``path`` at time t (s)."""
        return self.poses(np.array([t]))[0, self.paths.index(path)]


def target_nodes(run: RunData) -> TargetNodes | None:
    """The target's nodes of a capture run (None: the run has no target)."""
    capture = run.capture
    if capture is None:
        return None
    riding = [(obstacle_node(k, ob), ob.placement().homogeneous)
              for k, ob in enumerate(run.scenario.obstacles) if ob.on_target]
    paths = [path for path, _ in riding] + ["target/body_frame", "target/grasp_frame"]
    poses = [pose for _, pose in riding] + [np.eye(4), capture.grasp.T_body_frame]
    return TargetNodes(capture.motion, tuple(paths), np.array(poses, dtype=float))


def draw_target(root: meshcat.Visualizer, nodes: TargetNodes, times: FloatArray,
                triad_m: float) -> None:
    """The triads (placed at the first time) and the grasp frame's path over ``times`` (s)."""
    poses = nodes.poses(times)
    for name, size in (("body_frame", 0.6 * triad_m), ("grasp_frame", triad_m)):
        path = f"target/{name}"
        root[path].set_object(mg.triad(size))
        root[path].set_transform(poses[0, nodes.paths.index(path)])
    trace = poses[:, nodes.paths.index("target/grasp_frame"), :3, 3].T.astype(np.float32)
    root["target/grasp_trace"].set_object(
        mg.Line(mg.PointsGeometry(trace), mg.LineBasicMaterial(color=GRASP_TRACE_COLOR)))


def target_points(nodes: TargetNodes, times: FloatArray) -> FloatArray:
    """(T·K, 3) where the target's nodes are at the times (s): what the camera must frame."""
    return nodes.poses(times)[:, :, :3, 3].reshape(-1, 3)
