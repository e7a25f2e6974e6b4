"""The Meshcat scene of a run: the moving system, obstacles, traces, goal, and its animation.

Everything sits under the node ``ffplan``, placed so that the motion is centred at the viewer's
origin (the orbit centre of Meshcat's camera); the grid still lines up with CS_ine's 0.5 m
multiples. Scene nodes (toggle them in the viewer's "Scene" panel):

- ``ffplan/chaser``: the URDF visuals, animated with the satellite translating and rotating;
- ``ffplan/satellite_frame``: a triad on the satellite frame CS_s (animated);
- ``ffplan/goal``: the goal state as a translucent green ghost with its satellite triad, and
  the target end-effector position;
- ``ffplan/obstacles``, ``ffplan/end_effector_trace``, ``ffplan/system_com``, ``ffplan/cs_ine``;
- ``ffplan/trees``: the tree edges projected into the workspace (with ``trees=True``);
- a capture run's moving target (:mod:`ffplan.viz.target_scene`): its obstacles animated
  with it, ``ffplan/target`` with its body and grasp frames and the grasp frame's path.
"""

from __future__ import annotations

from dataclasses import dataclass

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from pinocchio.visualize import MeshcatVisualizer

from ffplan._types import FloatArray, IntArray
from ffplan.collision.obstacles import Obstacle
from ffplan.viz.projection import edge_segments, end_effector_positions, split_states
from ffplan.viz.run_data import RunData
from ffplan.viz.target_scene import (
    TargetNodes,
    draw_target,
    obstacle_node,
    target_nodes,
    target_points,
)

ROOT = "ffplan"
GHOST_RGBA = [0.25, 0.85, 0.35, 0.3]
TRACE_COLOR = 0xE040FB
OBSTACLE_COLOR = 0xD62728
TREE_COLORS = (0x4F9BE0, 0xFF9F3F)
#: thickness (m) of planar obstacles in the viewer (they are prisms across the plane)
PLANAR_OBSTACLE_THICKNESS = 0.1
#: Meshcat's camera: vertical field of view (deg)
CAMERA_FOV_DEG = 75.0


@dataclass(frozen=True)
class ReplayOptions:
    """What the replay shows.

    Attributes:
        fps: animation frames per second of trajectory time.
        max_frames: upper bound on the frames (the fps is lowered for long motions).
        trees: draw the tree edges projected into the workspace.
        max_tree_edges: edges per tree beyond which the drawn edges are subsampled.
        ghost: draw the goal state as a translucent ghost (of the collision geometry, which is
            light: the visual meshes of the 3D arms are several MB).
        collision_geometry: draw the moving robot's collision geometry instead of its visuals
            (a much smaller page for mesh robots).
    """

    fps: float = 30.0
    max_frames: int = 3000
    trees: bool = False
    max_tree_edges: int = 50_000
    ghost: bool = True
    collision_geometry: bool = False


def build_scene(vis: meshcat.Visualizer, run: RunData, options: ReplayOptions | None = None
                ) -> Animation:
    """Fill a Meshcat visualizer with a run's replay and set its animation (looping).

    Args:
        vis: a visualizer (a live server, or one on a :class:`SceneRecorder`).
        run: a run directory read with ``load_visuals=True``.
        options: what to show.

    Returns:
        The animation that was set.
    """
    options = options or ReplayOptions()
    root = vis[ROOT]
    target = target_nodes(run)
    centre, radius = _framing(run, target, options)
    root.set_transform(_translation(-centre))
    geometry = run.chaser.collision_model if options.collision_geometry else \
        run.chaser.visual_model
    robot = MeshcatVisualizer(run.chaser.model, None, geometry)
    robot.initViewer(viewer=vis)
    robot.loadViewerModel(rootNodeName=f"{ROOT}/chaser")
    q = run.configurations()
    robot.display(q[0])
    scale = _satellite_half_size(run)
    root["satellite_frame"].set_object(mg.triad(1.4 * scale))
    if options.ghost:
        _goal_ghost(vis, run, 1.4 * scale)
    _markers(root, run, scale)
    for k, ob in enumerate(run.scenario.obstacles):
        path = obstacle_node(k, ob)
        start = None  # a still obstacle; one on the target where it is at the first frame
        if target is not None and ob.on_target:
            start = target.pose_of(path, float(run.t[0]))
        _obstacle(root[path], ob, start)
    if target is not None:
        draw_target(root, target, _frame_times(run, options), 0.8 * scale)
    if options.trees:
        _trees(root["trees"], run, options.max_tree_edges)
    _camera(vis, run, radius)
    anim = _animation(vis, robot, run, q, options, target)
    vis.set_animation(anim, play=True, repetitions=float("inf"))
    return anim


def frame_rows(t: FloatArray, fps: float, max_frames: int) -> tuple[IntArray, float]:
    """Trajectory rows shown at the animation frames, and the frame rate used.

    Each frame shows the first sample at or after its time.
    """
    duration = float(t[-1] - t[0])
    fps = min(fps, max(1.0, (max_frames - 1) / max(duration, 1e-9)))
    n_frames = int(np.ceil(duration * fps)) + 1
    times = t[0] + np.arange(n_frames) / fps
    rows = np.clip(np.searchsorted(t, times), 0, t.size - 1)
    return rows, fps


def _frame_times(run: RunData, options: ReplayOptions) -> FloatArray:
    """The trajectory times (s) the animation frames show."""
    return run.t[frame_rows(run.t, options.fps, options.max_frames)[0]]


def _animation(vis: meshcat.Visualizer, robot: MeshcatVisualizer, run: RunData, q: FloatArray,
               options: ReplayOptions, target: TargetNodes | None) -> Animation:
    rows, fps = frame_rows(run.t, options.fps, options.max_frames)
    anim = Animation(default_framerate=fps)
    model, data = run.chaser.model, run.chaser.model.createData()
    geom_model = robot.visual_model
    geom_data = geom_model.createData()
    names = [robot.getViewerNodeName(g, pin.GeometryType.VISUAL)
             for g in geom_model.geometryObjects]
    for k, i in enumerate(rows):
        pin.forwardKinematics(model, data, q[i])
        pin.updateGeometryPlacements(model, data, geom_model, geom_data)
        frame = anim.at_frame(vis, k)
        for g, name in enumerate(names):
            # the animation sets position and orientation; the mesh scale stays from display()
            frame[name].set_transform(geom_data.oMg[g].homogeneous)
        frame[f"{ROOT}/satellite_frame"].set_transform(data.oMi[1].homogeneous)
    if target is not None:  # the target where it is at each frame's trajectory time
        for k, poses in enumerate(target.poses(run.t[rows])):
            frame = anim.at_frame(vis, k)
            for path, pose in zip(target.paths, poses, strict=True):
                frame[f"{ROOT}/{path}"].set_transform(pose)
    return anim


def _goal_ghost(vis: meshcat.Visualizer, run: RunData, triad_m: float) -> None:
    ghost = MeshcatVisualizer(run.chaser.model, None, run.chaser.collision_model)
    ghost.initViewer(viewer=vis)
    ghost.loadViewerModel(rootNodeName=f"{ROOT}/goal/ghost")
    q_goal = run.goal_configuration()
    ghost.display(q_goal)
    for g in run.chaser.collision_model.geometryObjects:
        vis[ghost.getViewerNodeName(g, pin.GeometryType.VISUAL)].set_property("color",
                                                                               GHOST_RGBA)
    data = run.chaser.model.createData()
    pin.forwardKinematics(run.chaser.model, data, q_goal)
    node = vis[ROOT]["goal"]["satellite_frame"]
    node.set_object(mg.triad(triad_m))
    node.set_transform(data.oMi[1].homogeneous)


def _markers(root: meshcat.Visualizer, run: RunData, scale: float) -> None:
    r = max(0.012, 0.05 * scale)
    goal = root["goal"]["end_effector"]
    goal.set_object(mg.Sphere(r), mg.MeshLambertMaterial(color=0x22DD55, opacity=0.8,
                                                          transparent=True))
    goal.set_transform(_translation(run.goal_ee))
    com = root["system_com"]
    com.set_object(mg.Sphere(0.6 * r), mg.MeshLambertMaterial(color=0xFFFFFF))
    com.set_transform(_translation(run.r_cm))
    root["cs_ine"].set_object(mg.triad(0.5 * scale))
    trace = run.ee_position.T.astype(np.float32)
    root["end_effector_trace"].set_object(
        mg.Line(mg.PointsGeometry(trace), mg.LineBasicMaterial(color=TRACE_COLOR)))


def _obstacle(node: meshcat.Visualizer, ob: Obstacle, pose: FloatArray | None = None) -> None:
    """An obstacle's shape at its place, or at ``pose`` (4, 4) in CS_ine (one on the target)."""
    material = mg.MeshLambertMaterial(color=OBSTACLE_COLOR, opacity=0.75, transparent=True)
    T = np.eye(4)
    if pose is None:
        T[:3, :3], T[:3, 3] = ob.rotation, ob.center
    else:
        T[:] = pose
    thickness = PLANAR_OBSTACLE_THICKNESS
    flat = ob.prism_height_m is not None  # a shape of the plane, a prism across it
    if ob.shape == "box" and ob.size is not None:
        size = np.array(ob.size, dtype=float)
        if flat:
            size[2] = thickness
        geometry: mg.Geometry = mg.Box(size.tolist())
    elif ob.shape == "sphere" and ob.radius is not None:
        geometry = (_z_cylinder(thickness, ob.radius) if flat else mg.Sphere(ob.radius))
    elif ob.shape in ("cylinder", "capsule") and ob.radius is not None and ob.length:
        length = thickness if flat and ob.shape == "cylinder" else ob.length
        geometry = _z_cylinder(length, ob.radius)
        if ob.shape == "capsule":
            for end, z in (("end_a", -0.5 * ob.length), ("end_b", 0.5 * ob.length)):
                node[end].set_object(mg.Sphere(ob.radius), material)
                node[end].set_transform(_translation(np.array([0.0, 0.0, z])))
    elif ob.shape == "mesh" and ob.file is not None:
        geometry = _mesh_file(ob)
        if ob.scale is not None:
            T[:3, :3] = T[:3, :3] @ np.diag(ob.scale)
    else:
        return
    node.set_object(geometry, material)
    node.set_transform(T)


def _mesh_file(ob: Obstacle) -> mg.Geometry:
    assert ob.file is not None
    suffix = ob.file.suffix.lower()
    if suffix == ".obj":
        return mg.ObjMeshGeometry.from_file(str(ob.file))
    if suffix == ".dae":
        return mg.DaeMeshGeometry.from_file(str(ob.file))
    return mg.StlMeshGeometry.from_file(str(ob.file))


class _ZCylinder(mg.Cylinder):
    """A cylinder along z (three.js cylinders run along y)."""

    def intrinsic_transform(self) -> FloatArray:
        return np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0],
                         [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


def _z_cylinder(length: float, radius: float) -> mg.Geometry:
    return _ZCylinder(length, radius)


def _trees(node: meshcat.Visualizer, run: RunData, max_edges: int) -> None:
    for k, tree in enumerate(run.trees):
        theta, _, att = split_states(run.chaser, tree.states)
        pts = end_effector_positions(run.chaser, theta, att, run.r_cm)
        seg = edge_segments(pts, tree.parents)
        if seg.shape[0] > max_edges:
            seg = seg[np.linspace(0, seg.shape[0] - 1, max_edges).astype(int)]
        positions = seg.reshape(-1, 3).T.astype(np.float32)
        child = node["AB"[k]]
        child.set_object(mg.LineSegments(mg.PointsGeometry(positions),
                                         mg.LineBasicMaterial(color=TREE_COLORS[k % 2],
                                                              opacity=0.5, transparent=True)))


def _satellite_half_size(run: RunData) -> float:
    """Half the largest extent of the satellite body (m), from its collision box."""
    import coal

    for geom in run.chaser.collision_model.geometryObjects:
        if geom.parentJoint == 1 and isinstance(geom.geometry, coal.Box):
            return float(np.max(geom.geometry.halfSide))
    return 0.25


def _framing(run: RunData, target: TargetNodes | None, options: ReplayOptions
             ) -> tuple[FloatArray, float]:
    """Centre (rounded to the 0.5 m grid) and radius (m) of what moves and the obstacles."""
    pts = [run.ee_position, run.base_position, run.goal_ee[None, :]]
    pts += [np.asarray(ob.center)[None, :] for ob in run.scenario.obstacles if not ob.on_target]
    if target is not None:
        pts.append(target_points(target, _frame_times(run, options)))
    allp = np.concatenate(pts)
    half = _satellite_half_size(run)
    lo, hi = allp.min(axis=0) - half, allp.max(axis=0) + half
    centre = np.round(0.5 * (lo + hi) / 0.5) * 0.5
    centre[run.dim :] = 0.0  # a planar run stays in z = 0
    radius = float(np.max(np.maximum(np.abs(hi - centre), np.abs(lo - centre))))
    return centre, max(radius, 0.5)


def _camera(vis: meshcat.Visualizer, run: RunData, radius: float) -> None:
    """Planar: looking down on the plane (X right, Y up); 3D: an oblique view from −Y."""
    distance = 1.05 * radius / np.tan(np.deg2rad(0.5 * CAMERA_FOV_DEG))
    if run.kind.io.in_plane:
        offset_world = np.array([0.0, -0.02, 1.0]) * distance
    else:
        direction = np.array([0.35, -1.0, 0.6])
        offset_world = 1.1 * distance * direction / np.linalg.norm(direction)
    # the camera's parent is rotated +90° about X: world (x, y, z) = local (x, −z, y)
    local = [offset_world[0], offset_world[2], -offset_world[1]]
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(v) for v in local])
    vis["/Axes"].set_property("visible", False)


def _translation(p: FloatArray) -> FloatArray:
    T = np.eye(4)
    T[:3, 3] = np.asarray(p, dtype=float)[:3]
    return T
