"""Obstacles of a scenario and their coal geometry."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from ffplan._quiet import quiet_stderr
from ffplan._types import FloatArray
from ffplan.robot.mesh_refs import MESH_SUFFIXES  # the formats coal parses, meshcat draws

SHAPES = ("box", "sphere", "cylinder", "capsule", "mesh")

#: extent (m) across the plane of the prism that stands for a planar obstacle
PLANAR_PRISM_HEIGHT = 1.0


@dataclass(frozen=True)
class Obstacle:
    """An obstacle: fixed in CS_ine, or fixed in the moving target (``on_target``).

    Attributes:
        shape: box | sphere | cylinder | capsule | mesh.
        center: position of the centre (m), shape (3,) (planar: z = 0).
        rotation_zyx: ZYX Euler angles (rad) of the obstacle frame.
        size: box edge lengths (m), shape (3,).
        radius: sphere / cylinder / capsule radius (m).
        length: cylinder / capsule length along the local z axis (m).
        file: mesh file (STL/OBJ/DAE) for ``mesh``.
        scale: mesh scale factors.
        name: label used in messages and replays.
        prism_height_m: set for the obstacles of a planar scenario, shapes of the plane z = 0:
            their extent (m) across the plane, as prisms. A sphere becomes a disc of this
            height (boxes and cylinders carry it in ``size`` and ``length``). None: a 3D
            obstacle.
        clearance_m: this obstacle's own hard clearance (m; ``[[obstacles]] clearance``), or
            None for the planner's ``clearance``.
        on_target: center and rotation are in the target's body frame (at its CoM); the
            obstacle moves with the target.
    """

    shape: str
    center: FloatArray
    rotation_zyx: FloatArray
    size: FloatArray | None = None
    radius: float | None = None
    length: float | None = None
    file: Path | None = None
    scale: FloatArray | None = None
    name: str = "obstacle"
    prism_height_m: float | None = None
    clearance_m: float | None = None
    on_target: bool = False

    @property
    def rotation(self) -> FloatArray:
        """Rotation matrix of the obstacle frame in CS_ine."""
        return np.asarray(Rotation.from_euler("ZYX", self.rotation_zyx).as_matrix())

    def placement(self) -> pin.SE3:
        """Pose of the obstacle frame in CS_ine (in the target's body frame if ``on_target``)."""
        return pin.SE3(self.rotation, np.asarray(self.center, dtype=float))

    def geometry(self) -> coal.CollisionGeometry:
        """The coal shape (planar obstacles become prisms across the plane)."""
        if self.shape == "box":
            assert self.size is not None
            return coal.Box(*[float(s) for s in self.size])
        if self.shape == "sphere":
            assert self.radius is not None
            if self.prism_height_m is not None:
                return coal.Cylinder(float(self.radius), float(self.prism_height_m))
            return coal.Sphere(float(self.radius))
        if self.shape == "cylinder":
            assert self.radius is not None and self.length is not None
            return coal.Cylinder(float(self.radius), float(self.length))
        if self.shape == "capsule":
            assert self.radius is not None and self.length is not None
            return coal.Capsule(float(self.radius), float(self.length))
        if self.shape == "mesh":
            assert self.file is not None
            return load_mesh(self.file, self.scale)
        raise ValueError(f"unknown obstacle shape '{self.shape}'; valid: {', '.join(SHAPES)}")


def load_mesh(file: Path, scale: FloatArray | None = None) -> coal.CollisionGeometry:
    """A mesh obstacle's coal geometry; only a mesh coal parses is accepted.

    Raises:
        ValueError: not an STL/OBJ/DAE file, unreadable, not a mesh, or no triangle in it.
    """
    if file.suffix.lower() not in MESH_SUFFIXES:
        raise ValueError(f"{file} is not an STL, OBJ or DAE mesh (by its name)")
    if not file.is_file():
        raise ValueError(f"mesh file not found: {file}")
    factors = np.ones(3) if scale is None else np.asarray(scale, dtype=float)
    with quiet_stderr():
        try:
            mesh = coal.MeshLoader().load(str(file), factors)
        except Exception as err:  # noqa: BLE001 - assimp's errors come as long C++ text
            raise ValueError(f"{file} is not a mesh coal can read") from err
    if mesh.num_tris < 1 or not np.all(np.isfinite(np.asarray(mesh.vertices()))):
        raise ValueError(f"{file} holds no usable triangle")
    return mesh

