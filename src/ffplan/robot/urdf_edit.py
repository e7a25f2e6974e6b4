"""Editing a URDF as yourdfpy reads it: joint poses, joint fix-ups, mesh URIs."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy

from ffplan.errors import ModelError
from ffplan.robot.bundled import package_dirs
from ffplan.robot.mesh_refs import installed_mesh_roots, resolve_mesh
from ffplan.robot.urdf_doc import UrdfDoc, read_urdf

#: Limits (rad) given to continuous joints, which the planner needs bounded.
CONTINUOUS_LIMIT = 2.0 * math.pi
#: what a bounded continuous joint gets where its ``<limit>`` has none (N·m, rad/s)
DEFAULT_EFFORT, DEFAULT_VELOCITY = 100.0, 1.0


def parse_urdf(path: Path) -> UrdfDoc:
    """The URDF file ``path`` as yourdfpy reads it (:func:`~ffplan.robot.urdf_doc.read_urdf`)."""
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}")
    return read_urdf(path)


def is_dummy_link(link: yourdfpy.Link) -> bool:
    """Whether a link is massless and has neither visual nor collision geometry."""
    massless = link.inertial is None or not link.inertial.mass
    return massless and not link.visuals and not link.collisions


def fix_joint(doc: UrdfDoc, joint: yourdfpy.Joint, freeze: bool) -> None:
    """Freeze a movable joint (at 0, clamped to its limits) or bound a continuous one.

    Raises:
        ModelError: a joint type other than revolute, prismatic, continuous and fixed.
    """
    kind, limit = joint.type, joint.limit
    if freeze:
        lo, hi = (0.0, 0.0)
        if limit is not None and kind != "continuous":
            lo, hi = (float(v or 0.0) for v in (limit.lower, limit.upper))
        q = min(max(0.0, lo), hi)
        if q != 0.0:
            axis = np.asarray(joint.axis, dtype=float)
            twist = np.zeros(6)  # the joint's motion at q (linear, angular), baked into origin
            start = 0 if kind == "prismatic" else 3
            twist[start : start + 3] = axis / np.linalg.norm(axis) * q
            joint.origin = doc.set_pose(doc.pose(joint.origin) * pin.exp6(pin.Motion(twist)))
        joint.type = "fixed"
        joint.limit = joint.axis = joint.mimic = joint.dynamics = None
        joint.calibration = joint.safety_controller = None
    elif kind == "continuous":
        joint.type = "revolute"
        bound = float(f"{CONTINUOUS_LIMIT:.12g}")
        joint.limit = yourdfpy.Limit(
            effort=DEFAULT_EFFORT if limit is None or limit.effort is None else limit.effort,
            velocity=DEFAULT_VELOCITY if limit is None or limit.velocity is None
            else limit.velocity,
            lower=-bound, upper=bound)
    elif kind not in ("fixed", "revolute", "prismatic"):
        raise ModelError(
            f"joint '{joint.name}' of {doc.path} is {kind}; an arm may have revolute,"
            " prismatic, continuous and fixed joints (freeze it with freeze_joints)"
        )


def mesh_uri(uri: str, source: Path, out_dir: Path) -> str:
    """A mesh URI of ``source`` as a URDF written into ``out_dir`` names it.

    ``package://`` URIs stay, rewritten to resolve through package_dirs(); a mesh file of the
    installed packages keeps its absolute path; any other mesh is named relative to
    ``out_dir``, which must hold it (ffplan reads a URDF's meshes only from its own folder).

    Raises:
        ModelError: the mesh is missing or lies outside ``out_dir`` and the packages.
    """
    if uri.startswith("package://"):
        parts = uri[len("package://") :].split("/")
        dirs = [Path(d) for d in package_dirs()]
        for i in range(len(parts) - 1):
            rest = "/".join(parts[i:])
            if any((d / rest).is_file() for d in dirs):
                return f"package://{rest}"
        raise ModelError(
            f"mesh {uri} of {source} is not found under the package directories"
            f" {', '.join(map(str, dirs))}"
        )
    path = resolve_mesh(uri, source.parent, [])
    if path is None:
        raise ModelError(f"mesh {uri} of {source} not found")
    if any(path.is_relative_to(r) for r in installed_mesh_roots()):
        return str(path)
    if not path.is_relative_to(out_dir.resolve()):
        raise ModelError(f"mesh {uri} of {source} lies outside {out_dir}, the folder of the "
                         "chaser URDF, and ffplan reads a URDF's meshes only from its own "
                         f"folder: write the chaser into a folder that holds {path.name}")
    return os.path.relpath(path, out_dir.resolve())
