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

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy

from ffplan._quiet import quiet_stderr
from ffplan.errors import ModelError
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.mesh_refs import mesh_refs
from ffplan.robot.urdf_doc import UrdfDoc, read_urdf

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
    doc = read_urdf(chaser.urdf_path)
    _set_base_inertial(doc, chaser)
    files = _portable_meshes(doc, chaser)
    text = doc.to_xml()
    _check_copy(text, chaser)
    return ModelCopy(text, files)


def _portable_meshes(doc: UrdfDoc, chaser: ChaserModel) -> dict[str, Path]:
    """Rewrite every mesh that is not a package's to its copy under meshes/; the copies.

    Only meshes that :func:`~ffplan.robot.mesh_refs.mesh_refs` accepts are copied: mesh files
    of the URDF's folder (checked again here, as they are copied) or the installed packages.
    """
    files: dict[str, Path] = {}
    copied: dict[Path, str] = {}
    for ref in mesh_refs(doc, chaser.package_dirs):
        if ref.installed and ref.mesh.filename.startswith("package://"):
            continue
        if ref.path not in copied:
            copied[ref.path] = f"{MESH_DIR}/{len(copied) + 1:03d}_{ref.path.name}"
            files[copied[ref.path]] = ref.path
        ref.mesh.filename = copied[ref.path]
    return files


def _inertia_params(doc: UrdfDoc, inertial: yourdfpy.Inertial | None) -> np.ndarray:
    """Dynamic parameters (pin.Inertia.toDynamicParameters) of a link's ``<inertial>``."""
    if inertial is None:
        return np.zeros(10)
    frame = doc.pose(inertial.origin)
    mass = float(inertial.mass or 0.0)
    inertia = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, float)
    R = frame.rotation
    return np.asarray(pin.Inertia(mass, frame.translation, R @ inertia @ R.T)
                      .toDynamicParameters())


def _inertial(doc: UrdfDoc, inertia: pin.Inertia) -> yourdfpy.Inertial:
    """``inertia`` as an ``<inertial>`` (its origin at the centre of mass, axes unturned)."""
    c = np.asarray(inertia.lever, dtype=float)
    return yourdfpy.Inertial(origin=doc.new_origin(" ".join(repr(float(x)) for x in c), "0 0 0"),
                             mass=float(inertia.mass),
                             inertia=np.array(inertia.inertia, dtype=float))


def _physical(inertia: pin.Inertia) -> bool:
    I_c = np.asarray(inertia.inertia, dtype=float)
    return inertia.mass > 0.0 and bool(np.all(np.linalg.eigvalsh(0.5 * (I_c + I_c.T)) > 0.0))


def _set_base_inertial(doc: UrdfDoc, chaser: ChaserModel) -> None:
    """Give the satellite the planned mass and inertia (the overrides) if they differ."""
    built = _build(doc.to_xml(), chaser)
    wanted = chaser.model.inertias[1]
    if built.inertias[1].isApprox(wanted, 1e-12):
        return
    roots = doc.root_links()
    if len(roots) != 1:
        raise ModelError(f"{chaser.urdf_path} has no single root link")
    links = {link.name: link for link in doc.robot.links}
    base = links[roots[0]]
    # the satellite composite is the root link plus every link fixed to it: change the root
    # link by the difference (dynamic parameters are linear in the inertia)
    delta = (np.asarray(wanted.toDynamicParameters())
             - np.asarray(built.inertias[1].toDynamicParameters()))
    own = pin.Inertia.FromDynamicParameters(_inertia_params(doc, base.inertial) + delta)
    if _physical(own):
        base.inertial = _inertial(doc, own)
        return
    # the difference would leave the root link unphysical: the whole composite goes on the
    # root link and the links fixed to it keep their geometry only
    base.inertial = _inertial(doc, wanted)
    fixed = [base.name]
    while fixed:
        parent = fixed.pop()
        for joint in doc.robot.joints:
            if joint.type == "fixed" and joint.parent == parent:
                links[joint.child].inertial = None
                fixed.append(joint.child)


def _build(text: str, chaser: ChaserModel) -> pin.Model:
    with quiet_stderr():
        try:
            return pin.buildModelFromXML(text, chaser.kind.layout.root_joint())
        except Exception as err:  # noqa: BLE001 - urdfdom's errors carry C++ text
            raise ModelError(f"the copy of {chaser.urdf_path} does not load: "
                             f"{str(err).splitlines()[0] if str(err) else err}") from err


def _check_copy(text: str, chaser: ChaserModel) -> None:
    model = _build(text, chaser)
    # the joints' placements bit for bit (yourdfpy writes the origins with their source text),
    # the inertias to round-off (the base overrides are written as decimal text)
    same = (model.njoints == chaser.model.njoints
            and all(np.array_equal(model.jointPlacements[j].homogeneous,
                                   chaser.model.jointPlacements[j].homogeneous)
                    and model.inertias[j].isApprox(chaser.model.inertias[j], 1e-9)
                    for j in range(1, model.njoints)))
    if not same:
        raise ModelError(f"the copy of {chaser.urdf_path} with the base overrides applied "
                         "does not give the planned model")
