"""Obstacles of a scenario and their coal geometry."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from ffplan._types import FloatArray

SHAPES = ("box", "sphere", "cylinder", "capsule", "mesh")

#: extent (m) across the plane of the prism that stands for a planar obstacle
PLANAR_PRISM_HEIGHT = 1.0


@dataclass(frozen=True)
class Obstacle:
    """A fixed obstacle in CS_ine.

    Attributes:
        shape: box | sphere | cylinder | capsule | mesh.
        center: position of the centre (m), shape (3,) (planar: z = 0).
        rotation_zyx: ZYX Euler angles (rad) of the obstacle frame.
        size: box edge lengths (m), shape (3,).
        radius: sphere / cylinder / capsule radius (m).
        length: cylinder / capsule length along the local z axis (m).
        file: mesh file (STL/OBJ/DAE) for ``mesh``.
        scale: mesh scale factors.
        planar: the obstacle is a prism across the plane z = 0.
        name: label used in messages and replays.
    """

    shape: str
    center: FloatArray
    rotation_zyx: FloatArray
    size: FloatArray | None = None
    radius: float | None = None
    length: float | None = None
    file: Path | None = None
    scale: FloatArray | None = None
    planar: bool = False
    name: str = "obstacle"

    @property
    def rotation(self) -> FloatArray:
        """Rotation matrix of the obstacle frame in CS_ine."""
        return np.asarray(Rotation.from_euler("ZYX", self.rotation_zyx).as_matrix())

    def placement(self) -> pin.SE3:
        """Pose of the obstacle frame in CS_ine."""
        return pin.SE3(self.rotation, np.asarray(self.center, dtype=float))

    def geometry(self) -> coal.CollisionGeometry:
        """The coal shape (planar obstacles become prisms across the plane)."""
        if self.shape == "box":
            assert self.size is not None
            return coal.Box(*[float(s) for s in self.size])
        if self.shape == "sphere":
            assert self.radius is not None
            if self.planar:
                return coal.Cylinder(float(self.radius), PLANAR_PRISM_HEIGHT)
            return coal.Sphere(float(self.radius))
        if self.shape == "cylinder":
            assert self.radius is not None and self.length is not None
            return coal.Cylinder(float(self.radius), float(self.length))
        if self.shape == "capsule":
            assert self.radius is not None and self.length is not None
            return coal.Capsule(float(self.radius), float(self.length))
        if self.shape == "mesh":
            assert self.file is not None
            loader = coal.MeshLoader()
            scale = np.ones(3) if self.scale is None else np.asarray(self.scale, dtype=float)
            return loader.load(str(self.file), scale)
        raise ValueError(f"unknown obstacle shape '{self.shape}'; valid: {', '.join(SHAPES)}")
