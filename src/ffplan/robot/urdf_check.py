"""A URDF checked before it is planned with: what Pinocchio would accept but cannot be flown.

Refused, each with a :class:`~ffplan.errors.ModelError` naming the file and the link or joint:

- a DTD (``<!DOCTYPE``, ``<!ENTITY``): urdfdom does not expand entities, so the file would
  mean one thing to ffplan's XML reader and another to Pinocchio;
- an ``<inertial>`` that no body has: a mass that is negative or not finite, moments that are
  not finite, an inertia matrix that is not positive semi-definite or whose principal moments
  break the triangle inequality (I1 + I2 ≥ I3);
- a moving body (a joint's child link with the links fixed to it) without mass;
- joints the planner cannot honour: continuous (unbounded), floating and planar joints,
  ``<mimic>`` joints, a revolute or prismatic axis of zero length, and no movable joint at all;
- meshes that are not mesh files of the URDF's folder or the installed packages
  (:mod:`ffplan.robot.mesh_refs`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from xml.parsers import expat

import numpy as np
import pinocchio as pin

from ffplan.errors import ModelError
from ffplan.robot.mesh_refs import mesh_refs

#: joint types of an arm (continuous ones are bounded by ffplan compose)
ARM_JOINT_TYPES = ("revolute", "prismatic", "fixed")
#: the largest link mass (kg) and principal moment (kg·m²) accepted: far past any spacecraft,
#: short of what overflows the dynamics (1e30 kg ended in a division by zero)
MAX_MASS_KG = 1e9
MAX_MOMENT_KGM2 = 1e12
#: the largest URDF file read (bytes; the bundled chasers are under 100 kB)
MAX_URDF_BYTES = 64 << 20
#: relative slack of the positive-semi-definite and triangle-inequality checks (round-off
#: of CAD exports)
INERTIA_RTOL = 1e-6


def read_urdf(path: Path) -> ET.Element:
    """The ``<robot>`` element of a URDF file, a DTD refused before anything is expanded.

    Raises:
        ModelError: unreadable, not XML (the message gives line and column, not the text),
            a DTD, or a root element other than ``<robot>``.
    """
    try:
        if not path.is_file() or path.stat().st_size > MAX_URDF_BYTES:
            raise ModelError(f"URDF {path}: not a regular file of at most "
                             f"{MAX_URDF_BYTES >> 20} MiB")
        data = path.read_bytes()
    except OSError as err:
        raise ModelError(f"cannot read URDF {path}: {err.strerror or err}") from err
    scan = expat.ParserCreate()

    def refuse(*_: object) -> None:
        raise ModelError(f"{path}: a URDF with a DTD (<!DOCTYPE> or <!ENTITY>) is not "
                         "accepted; write the values out")

    scan.StartDoctypeDeclHandler = refuse
    scan.EntityDeclHandler = refuse
    try:
        scan.Parse(data, True)
        root = ET.fromstring(data)
    except expat.ExpatError as err:
        raise ModelError(f"cannot parse URDF {path}: not well-formed XML at line "
                         f"{err.lineno}, column {err.offset}") from err
    except ET.ParseError as err:
        raise ModelError(f"cannot parse URDF {path}: not well-formed XML at line "
                         f"{err.position[0]}, column {err.position[1]}") from err
    if root.tag != "robot":
        raise ModelError(f"{path} is not a URDF: root element <{root.tag}>, expected <robot>")
    return root


def check_urdf(path: Path, package_dirs: list[str]) -> ET.Element:
    """Every check of the module docstring that the XML alone decides; returns the root.

    Raises:
        ModelError: the first problem found, naming ``path`` and the link or joint.
    """
    root = read_urdf(path)
    for link in root.iter("link"):
        where = f"{path}: link '{link.get('name')}'"
        inertial = link.find("inertial")
        if inertial is not None:
            _check_inertial(inertial, where)
        for shape in link.iterfind("*/geometry/*"):
            _check_shape(shape, where)
    movable = 0
    for joint in root.iter("joint"):
        _check_joint(joint, f"{path}: joint '{joint.get('name')}'")
        movable += joint.get("type") != "fixed"
    if movable == 0:
        raise ModelError(f"{path} has no movable joint: a chaser needs at least one revolute or "
                         "prismatic arm joint")
    mesh_refs(root, path, package_dirs)
    return root


def check_bodies(model: pin.Model, path: Path, first: int) -> None:
    """Every moving body of a built model, from joint ``first`` on, has a positive mass.

    Raises:
        ModelError: names the joint and the link it moves.
    """
    for j in range(first, model.njoints):
        if not model.inertias[j].mass > 0.0:
            links = [f.name for f in model.frames
                     if f.parentJoint == j and f.type == pin.FrameType.BODY]
            raise ModelError(
                f"{path}: joint '{model.names[j]}' moves link '{links[0] if links else '?'}'"
                " (with the links fixed to it), which has no mass (no <inertial>, or mass 0):"
                " every moving link needs a positive mass")


def _number(element: ET.Element | None, key: str, where: str) -> float:
    text = "0" if element is None else element.get(key, "0")
    try:
        value = float(text)
    except ValueError:
        raise ModelError(f"{where}: {key} is not a number") from None
    if not math.isfinite(value):
        raise ModelError(f"{where}: {key} is not finite")
    return value


def _check_inertial(inertial: ET.Element, where: str) -> None:
    mass = _number(inertial.find("mass"), "value", f"{where} <inertial><mass>")
    if mass < 0.0:
        raise ModelError(f"{where}: negative mass ({mass:g} kg); a mass is ≥ 0")
    if mass > MAX_MASS_KG:
        raise ModelError(f"{where}: a mass of {mass:g} kg; at most {MAX_MASS_KG:g} kg")
    node = inertial.find("inertia")
    v = {k: _number(node, k, f"{where} <inertia>")
         for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    inertia = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                        [v["ixz"], v["iyz"], v["izz"]]])
    moments = np.linalg.eigvalsh(inertia)
    slack = INERTIA_RTOL * max(float(np.abs(moments).max()), 1e-300)
    if moments[0] < -slack:
        raise ModelError(f"{where}: the inertia is not positive semi-definite (principal "
                         f"moments {', '.join(f'{m:.6g}' for m in moments)} kg·m²)")
    if moments[2] > MAX_MOMENT_KGM2:
        raise ModelError(f"{where}: a principal moment of {moments[2]:g} kg·m²; at most "
                         f"{MAX_MOMENT_KGM2:g}")
    if moments[0] + moments[1] < moments[2] - slack:
        raise ModelError(f"{where}: the principal moments {', '.join(f'{m:.6g}' for m in moments)}"
                         " kg·m² break the triangle inequality (I1 + I2 ≥ I3): no body has them")


#: the dimensions (attribute: count) of URDF's primitive shapes
SHAPE_SIZES = {"box": {"size": 3}, "sphere": {"radius": 1},
               "cylinder": {"radius": 1, "length": 1}, "capsule": {"radius": 1, "length": 1}}


def _check_shape(shape: ET.Element, where: str) -> None:
    """A primitive's dimensions are finite and positive (a zero cylinder crashed coal)."""
    for key, count in SHAPE_SIZES.get(shape.tag, {}).items():
        try:
            values = np.array([float(v) for v in shape.get(key, "").split()])
        except ValueError:
            values = np.zeros(0)
        if values.shape != (count,) or not np.all(np.isfinite(values) & (values > 0.0)):
            what = f"{count} finite numbers" if count > 1 else "a finite number"
            raise ModelError(f"{where}: <{shape.tag} {key}> must be {what} > 0 (m)")


def _check_joint(joint: ET.Element, where: str) -> None:
    kind = joint.get("type")
    if kind == "continuous":
        raise ModelError(f"{where} is continuous (unbounded); ffplan plans bounded joints: make "
                         "it revolute with <limit lower=... upper=...> (ffplan compose does this)")
    if kind not in ARM_JOINT_TYPES:
        what = f"is {kind}" if kind else "has no type"
        raise ModelError(f"{where} {what}; an arm's joints are revolute, prismatic or fixed")
    if joint.find("mimic") is not None:
        raise ModelError(f"{where} mimics another joint (<mimic>), which ffplan does not honour:"
                         " remove the <mimic> or make the joint fixed (ffplan compose freezes "
                         "mimic joints)")
    axis = joint.find("axis")
    if kind != "fixed" and axis is not None:
        try:
            xyz = np.array([float(x) for x in axis.get("xyz", "1 0 0").split()])
        except ValueError:
            raise ModelError(f"{where}: <axis xyz> is not three numbers") from None
        if xyz.shape != (3,) or not np.all(np.isfinite(xyz)) or not np.linalg.norm(xyz) > 0:
            raise ModelError(f"{where}: <axis xyz> must be three finite numbers, not all zero")
