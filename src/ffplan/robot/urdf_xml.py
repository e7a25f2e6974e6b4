"""Editing the elements of a URDF tree: parsing, joint poses, joint fix-ups, mesh URIs."""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffplan.errors import ModelError
from ffplan.robot.bundled import package_dirs
from ffplan.robot.mesh_refs import installed_mesh_roots, resolve_mesh
from ffplan.robot.urdf_check import read_urdf

#: Limits (rad) given to continuous joints, which the planner needs bounded.
CONTINUOUS_LIMIT = 2.0 * math.pi


def parse_urdf(path: Path) -> ET.Element:
    """The ``<robot>`` root element of the URDF file ``path`` (a DTD refused: :func:`read_urdf`)."""
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}")
    return read_urdf(path)


def joint_ref(joint: ET.Element, tag: str) -> str:
    """The link named by a joint's ``<parent>`` or ``<child>`` (``tag``)."""
    node = joint.find(tag)
    if node is None or not node.get("link"):
        raise ModelError(f"joint '{joint.get('name')}' has no <{tag} link=...>")
    return node.get("link", "")


def is_dummy_link(link: ET.Element) -> bool:
    """Whether a link is massless and has neither visual nor collision geometry."""
    mass = link.find("inertial/mass")
    massless = mass is None or float(mass.get("value", 0.0)) == 0.0
    return massless and link.find("visual") is None and link.find("collision") is None


def _floats(text: str | None) -> np.ndarray:
    try:
        values = np.array([float(v) for v in (text or "0 0 0").split()], dtype=float)
    except ValueError as err:
        raise ModelError(f"bad vector '{text}' in a joint of the arm URDF: {err}") from err
    if values.shape != (3,):
        raise ModelError(f"bad vector '{text}' in a joint of the arm URDF: expected 3 numbers")
    return values


def joint_origin(joint: ET.Element) -> pin.SE3:
    """The pose of a joint's ``<origin>`` (identity when absent)."""
    node = joint.find("origin")
    if node is None:
        return pin.SE3.Identity()
    return pin.SE3(pin.rpy.rpyToMatrix(_floats(node.get("rpy"))), _floats(node.get("xyz")))


def set_joint_origin(joint: ET.Element, pose: pin.SE3) -> None:
    """Write ``pose`` into a joint's ``<origin>`` (created if absent)."""
    node = joint.find("origin")
    if node is None:
        node = ET.SubElement(joint, "origin")
    node.set("xyz", " ".join(f"{v:.12g}" for v in pose.translation))
    node.set("rpy", " ".join(f"{v:.12g}" for v in pin.rpy.matrixToRpy(pose.rotation)))


def fix_joint(joint: ET.Element, freeze: bool, source: Path) -> None:
    """Freeze a movable joint (at 0, clamped to its limits) or bound a continuous one.

    Raises:
        ModelError: a joint type other than revolute, prismatic, continuous and fixed.
    """
    kind = joint.get("type")
    limit = joint.find("limit")
    if freeze:
        lo, hi = (0.0, 0.0)
        if limit is not None and kind != "continuous":
            lo, hi = (float(limit.get(k, 0.0)) for k in ("lower", "upper"))
        q = min(max(0.0, lo), hi)
        if q != 0.0:
            axis_node = joint.find("axis")
            axis = _floats("1 0 0" if axis_node is None else axis_node.get("xyz"))
            twist = np.zeros(6)  # the joint's motion at q (linear, angular), baked into origin
            start = 0 if kind == "prismatic" else 3
            twist[start : start + 3] = axis / np.linalg.norm(axis) * q
            set_joint_origin(joint, joint_origin(joint) * pin.exp6(pin.Motion(twist)))
        joint.set("type", "fixed")
        for tag in ("limit", "axis", "mimic", "dynamics", "calibration", "safety_controller"):
            for node in joint.findall(tag):
                joint.remove(node)
    elif kind == "continuous":
        joint.set("type", "revolute")
        limit = limit if limit is not None else ET.SubElement(joint, "limit")
        limit.set("lower", f"{-CONTINUOUS_LIMIT:.12g}")
        limit.set("upper", f"{CONTINUOUS_LIMIT:.12g}")
        limit.set("effort", limit.get("effort", "100"))
        limit.set("velocity", limit.get("velocity", "1"))
    elif kind not in ("fixed", "revolute", "prismatic"):
        raise ModelError(
            f"joint '{joint.get('name')}' of {source} is {kind}; an arm may have revolute,"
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
