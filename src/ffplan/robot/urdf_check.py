"""A URDF checked before it is planned with: what Pinocchio would accept but cannot be flown.

The file is read by yourdfpy (:func:`ffplan.robot.urdf_doc.read_urdf`: a DTD, malformed XML
and elements yourdfpy cannot read are refused there) and its dataclasses are checked here.
Refused, each with a :class:`~ffplan.errors.ModelError` naming the file and the link or joint:

- an ``<inertial>`` that no body has: a mass that is negative or not finite, moments that are
  not finite, an inertia matrix that is not positive semi-definite or whose principal moments
  break the triangle inequality (I1 + I2 ≥ I3);
- a moving body (a joint's child link with the links fixed to it) without mass;
- joints the planner cannot honour: continuous (unbounded), floating and planar joints,
  ``<mimic>`` joints (not honoured: ffplan plans every movable joint as a coordinate of its
  own), a revolute or prismatic axis of zero length, and no movable joint at all;
- what yourdfpy's validation refuses (a revolute or prismatic joint without ``<limit>``, a
  limit without ``effort`` or ``velocity``, ...);
- meshes that are not mesh files of the URDF's folder or the installed packages
  (:mod:`ffplan.robot.mesh_refs`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy

from ffplan.errors import ModelError
from ffplan.robot.mesh_refs import mesh_refs
from ffplan.robot.urdf_doc import MAX_URDF_BYTES as MAX_URDF_BYTES  # re-exported
from ffplan.robot.urdf_doc import UrdfDoc, read_urdf, validate

#: joint types of an arm (continuous ones are bounded by ffplan compose)
ARM_JOINT_TYPES = ("revolute", "prismatic", "fixed")
#: the largest link mass (kg) and principal moment (kg·m²) accepted: far past any spacecraft,
#: short of what overflows the dynamics (1e30 kg ended in a division by zero)
MAX_MASS_KG = 1e9
MAX_MOMENT_KGM2 = 1e12
#: relative slack of the positive-semi-definite and triangle-inequality checks (round-off
#: of CAD exports)
INERTIA_RTOL = 1e-6


def check_urdf(path: Path, package_dirs: list[str]) -> UrdfDoc:
    """Every check of the module docstring that the file alone decides; returns it as read.

    Raises:
        ModelError: the first problem found, naming ``path`` and the link or joint.
    """
    doc = read_urdf(path)
    for link in doc.robot.links:
        where = f"{path}: link '{link.name}'"
        if link.inertial is not None:
            _check_inertial(link.inertial, where)
        for part in (*link.visuals, *link.collisions):
            _check_shape(part.geometry, where)
    movable = 0
    for joint in doc.robot.joints:
        _check_joint(joint, f"{path}: joint '{joint.name}'")
        movable += joint.type != "fixed"
    if movable == 0:
        raise ModelError(f"{path} has no movable joint: a chaser needs at least one revolute or "
                         "prismatic arm joint")
    validate(doc)
    mesh_refs(doc, package_dirs)
    return doc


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


def _finite(value: float | None, key: str, where: str) -> float:
    if value is None or not math.isfinite(value):
        raise ModelError(f"{where}: {key} is not finite")
    return float(value)


def _check_inertial(inertial: yourdfpy.Inertial, where: str) -> None:
    for part in ("mass", "inertia"):
        if getattr(inertial, part) is None:  # urdfdom would drop the whole <inertial>
            raise ModelError(f"{where}: <inertial> has no <{part}>")
    mass = _finite(inertial.mass, "value", f"{where} <inertial><mass>")
    if mass < 0.0:
        raise ModelError(f"{where}: negative mass ({mass:g} kg); a mass is ≥ 0")
    if mass > MAX_MASS_KG:
        raise ModelError(f"{where}: a mass of {mass:g} kg; at most {MAX_MASS_KG:g} kg")
    inertia = np.asarray(inertial.inertia, dtype=float)
    for key, (i, j) in zip(("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
                           ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)), strict=True):
        _finite(inertia[i, j], key, f"{where} <inertia>")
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


#: the dimensions (attribute: count) of the primitive shapes yourdfpy reads
SHAPE_SIZES = {"box": {"size": 3}, "sphere": {"radius": 1},
               "cylinder": {"radius": 1, "length": 1}}


def _check_shape(geometry: yourdfpy.Geometry, where: str) -> None:
    """A primitive's dimensions are finite and positive (a zero cylinder crashed coal)."""
    for tag, sizes in SHAPE_SIZES.items():
        shape = getattr(geometry, tag)
        for key, count in sizes.items() if shape is not None else ():
            values = np.atleast_1d(np.asarray(getattr(shape, key), dtype=float))
            if values.shape != (count,) or not np.all(np.isfinite(values) & (values > 0.0)):
                what = f"{count} finite numbers" if count > 1 else "a finite number"
                raise ModelError(f"{where}: <{tag} {key}> must be {what} > 0 (m)")


def _check_joint(joint: yourdfpy.Joint, where: str) -> None:
    kind = joint.type
    if kind == "continuous":
        raise ModelError(f"{where} is continuous (unbounded); ffplan plans bounded joints: make "
                         "it revolute with <limit lower=... upper=...> (ffplan compose does this)")
    if kind not in ARM_JOINT_TYPES:
        what = f"is {kind}" if kind else "has no type"
        if kind and kind not in ("floating", "planar"):
            what = "is of a type URDF does not have"
        raise ModelError(f"{where} {what}; an arm's joints are revolute, prismatic or fixed")
    if joint.mimic is not None:
        raise ModelError(f"{where} mimics another joint (<mimic>), which ffplan does not honour:"
                         " remove the <mimic> or make the joint fixed (ffplan compose freezes "
                         "mimic joints)")
    xyz = np.asarray(joint.axis, dtype=float)
    if kind != "fixed" and (xyz.shape != (3,) or not np.all(np.isfinite(xyz))
                            or not np.linalg.norm(xyz) > 0):
        raise ModelError(f"{where}: <axis xyz> must be three finite numbers, not all zero")
