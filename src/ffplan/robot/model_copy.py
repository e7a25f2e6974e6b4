"""The URDF a run was planned with, as the run directory keeps it (``model.urdf``).

The copy carries the scenario's base overrides (``base_mass``, ``base_inertia``,
``base_mass_scale``) in the satellite's ``<inertial>``, so loading it gives the very model that
was planned with. Mesh URIs that resolve into the installed packages (``package://`` into
ffplan's bundled models or example-robot-data, as the bundled URDFs write them) are kept; every
other mesh (relative or absolute paths, ``file://``) is copied next to it under ``meshes/`` and
referenced by a relative path, so a run directory copied elsewhere still loads. Only mesh files
of the URDF's own folder are copied (:mod:`ffplan.robot.mesh_refs`): a ``/etc/passwd`` named as a
mesh is refused, never copied.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffplan._quiet import quiet_stderr
from ffplan.errors import ModelError
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.mesh_refs import mesh_refs
from ffplan.robot.urdf_check import read_urdf

#: file name of the model inside a run directory
MODEL_FILE = "model.urdf"
#: folder of copied meshes inside a run directory
MESH_DIR = "meshes"


@dataclass(frozen=True)
class ModelCopy:
    """The text of ``model.urdf`` and the mesh files to copy beside it.

    Attributes:
        urdf_text: the URDF, overrides applied, mesh references rewritten.
        files: run-directory relative path → source file of every copied mesh.
    """

    urdf_text: str
    files: dict[str, Path] = field(default_factory=dict)


def model_copy(chaser: ChaserModel) -> ModelCopy:
    """The run directory's copy of the chaser's URDF (overrides applied, meshes portable).

    Raises:
        ModelError: the URDF cannot be read back, a mesh cannot be found, or the copy would not
            load as the planned model.
    """
    root = read_urdf(chaser.urdf_path)
    _set_base_inertial(root, chaser)
    files = _portable_meshes(root, chaser)
    ET.indent(root)
    text = ET.tostring(root, encoding="unicode") + "\n"
    _check_copy(text, chaser)
    return ModelCopy(text, files)


def _portable_meshes(root: ET.Element, chaser: ChaserModel) -> dict[str, Path]:
    """Rewrite every mesh that is not a package's to its copy under meshes/; the copies.

    Only meshes that :func:`~ffplan.robot.mesh_refs.mesh_refs` accepts are copied: mesh files
    of the URDF's folder (checked again here, as they are copied) or the installed packages.
    """
    files: dict[str, Path] = {}
    copied: dict[Path, str] = {}
    for ref in mesh_refs(root, chaser.urdf_path, chaser.package_dirs):
        if ref.installed and ref.element.get("filename", "").startswith("package://"):
            continue
        if ref.path not in copied:
            copied[ref.path] = f"{MESH_DIR}/{len(copied) + 1:03d}_{ref.path.name}"
            files[copied[ref.path]] = ref.path
        ref.element.set("filename", copied[ref.path])
    return files


def _inertia_params(element: ET.Element | None) -> np.ndarray:
    """Dynamic parameters (pin.Inertia.toDynamicParameters) of a link's ``<inertial>``."""
    if element is None:
        return np.zeros(10)
    origin = element.find("origin")
    xyz = np.zeros(3) if origin is None else np.fromstring(origin.get("xyz", "0 0 0"), sep=" ")
    rpy = np.zeros(3) if origin is None else np.fromstring(origin.get("rpy", "0 0 0"), sep=" ")
    mass_el, inertia_el = element.find("mass"), element.find("inertia")
    mass = 0.0 if mass_el is None else float(mass_el.get("value", "0"))
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    v = {k: 0.0 if inertia_el is None else float(inertia_el.get(k, "0")) for k in keys}
    inertia = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                        [v["ixz"], v["iyz"], v["izz"]]])
    R = pin.rpy.rpyToMatrix(*rpy)
    return np.asarray(pin.Inertia(mass, xyz, R @ inertia @ R.T).toDynamicParameters())


def _write_inertial(link: ET.Element, inertia: pin.Inertia) -> None:
    for old in link.findall("inertial"):
        link.remove(old)
    element = ET.Element("inertial")
    c = np.asarray(inertia.lever, dtype=float)
    ET.SubElement(element, "origin", {"xyz": " ".join(repr(float(x)) for x in c),
                                      "rpy": "0 0 0"})
    ET.SubElement(element, "mass", {"value": repr(float(inertia.mass))})
    I_c = np.asarray(inertia.inertia, dtype=float)
    moments = {"ixx": I_c[0, 0], "ixy": I_c[0, 1], "ixz": I_c[0, 2], "iyy": I_c[1, 1],
               "iyz": I_c[1, 2], "izz": I_c[2, 2]}
    ET.SubElement(element, "inertia", {k: repr(float(v)) for k, v in moments.items()})
    link.insert(0, element)


def _physical(inertia: pin.Inertia) -> bool:
    I_c = np.asarray(inertia.inertia, dtype=float)
    return inertia.mass > 0.0 and bool(np.all(np.linalg.eigvalsh(0.5 * (I_c + I_c.T)) > 0.0))


def _set_base_inertial(root: ET.Element, chaser: ChaserModel) -> None:
    """Give the satellite the planned mass and inertia (the overrides) if they differ."""
    built = _build(ET.tostring(root, encoding="unicode"), chaser)
    wanted = chaser.model.inertias[1]
    if built.inertias[1].isApprox(wanted, 1e-12):
        return
    links = {link.get("name"): link for link in root.findall("link")}
    joints = root.findall("joint")
    children = {j.find("child").get("link") for j in joints  # type: ignore[union-attr]
                if j.find("child") is not None}
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        raise ModelError(f"{chaser.urdf_path} has no single root link")
    base_name = roots[0]
    base = links[base_name]
    # the satellite composite is the root link plus every link fixed to it: change the root
    # link by the difference (dynamic parameters are linear in the inertia)
    delta = (np.asarray(wanted.toDynamicParameters())
             - np.asarray(built.inertias[1].toDynamicParameters()))
    own = pin.Inertia.FromDynamicParameters(_inertia_params(base.find("inertial")) + delta)
    if _physical(own):
        _write_inertial(base, own)
        return
    # the difference would leave the root link unphysical: the whole composite goes on the
    # root link and the links fixed to it keep their geometry only
    _write_inertial(base, wanted)
    fixed = [base_name]
    while fixed:
        parent = fixed.pop()
        for j in joints:
            p, c = j.find("parent"), j.find("child")
            if j.get("type") == "fixed" and p is not None and c is not None \
                    and p.get("link") == parent:
                child = links[c.get("link")]
                for old in child.findall("inertial"):
                    child.remove(old)
                fixed.append(str(c.get("link")))


def _build(text: str, chaser: ChaserModel) -> pin.Model:
    with quiet_stderr():
        try:
            return pin.buildModelFromXML(text, chaser.kind.root_joint())
        except Exception as err:  # noqa: BLE001 - urdfdom's errors carry C++ text
            raise ModelError(f"the copy of {chaser.urdf_path} does not load: "
                             f"{str(err).splitlines()[0] if str(err) else err}") from err


def _check_copy(text: str, chaser: ChaserModel) -> None:
    model = _build(text, chaser)
    same = (model.njoints == chaser.model.njoints
            and all(model.inertias[j].isApprox(chaser.model.inertias[j], 1e-9)
                    for j in range(1, model.njoints)))
    if not same:
        raise ModelError(f"the copy of {chaser.urdf_path} with the base overrides applied "
                         "does not give the planned model")
