"""The mesh files a URDF names, resolved and checked before anything reads or copies them.

A URDF's ``<mesh filename=...>`` may name any file: ``/etc/passwd``, ``package://../../x`` or
a private key dressed up as a mesh. ffplan reads (and copies into a run directory) only

- files under the URDF's own directory tree (the run directory, for its ``model.urdf``) that
  coal parses as an STL, OBJ or DAE mesh with at least one finite triangle (a collision mesh
  also spans a volume: its convex hull needs four points off one plane), and
- files of the installed model packages (ffplan's bundled models, example-robot-data).

Anything else is refused with a :class:`~ffplan.errors.ModelError` naming the link and the
URI, never the file's content.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import yourdfpy

from ffplan._quiet import quiet_stderr
from ffplan.errors import ModelError
from ffplan.robot.bundled import example_robot_data_dir, models_dir
from ffplan.robot.urdf_doc import UrdfDoc

#: file name endings of the meshes ffplan reads: what coal (assimp) parses, meshcat draws
MESH_SUFFIXES = (".stl", ".obj", ".dae")


@dataclass(frozen=True)
class MeshRef:
    """One ``<mesh>`` of a URDF, resolved.

    Attributes:
        mesh: yourdfpy's ``<mesh>`` (its ``filename`` is the URI; a copy rewrites it).
        link: the name of the link that carries it.
        path: the file it names (symlinks resolved).
        installed: whether the file lies in an installed model package (kept as a reference
            in a run directory's copy of the URDF; every other mesh is copied).
    """

    mesh: yourdfpy.Mesh
    link: str
    path: Path
    installed: bool


def installed_mesh_roots() -> list[Path]:
    """Folders whose meshes a copied URDF may keep referencing (``package://``)."""
    roots = [models_dir().resolve()]
    erd = example_robot_data_dir()
    if erd is not None:
        roots.append(erd.resolve())
    return roots


def resolve_mesh(uri: str, urdf_dir: Path, package_dirs: list[str]) -> Path | None:
    """The file a URDF mesh URI names (as Pinocchio resolves it), symlinks resolved, or None."""
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        for d in package_dirs:
            candidate = Path(d) / rest
            if candidate.is_file():
                return candidate.resolve()
        return None
    path = Path(uri[len("file://") :] if uri.startswith("file://") else uri)
    path = path if path.is_absolute() else urdf_dir / path
    return path.resolve() if path.is_file() else None


def mesh_refs(doc: UrdfDoc, package_dirs: list[str], tree: Path | None = None) -> list[MeshRef]:
    """Every mesh of a URDF, each checked to be a mesh file ffplan may read.

    Args:
        doc: the URDF as read (relative URIs are relative to its folder; messages name it).
        package_dirs: where ``package://`` URIs are looked up.
        tree: the folder whose files may be read; default: the URDF's folder.

    Raises:
        ModelError: a mesh is missing, lies outside ``tree`` and the installed packages, is
            not named ``.stl``, ``.obj`` or ``.dae``, or does not parse as such a mesh.
    """
    urdf = doc.path
    allowed = (tree or urdf.parent).resolve()
    installed = installed_mesh_roots()
    refs: list[MeshRef] = []
    for link in doc.robot.links:
        parts = [(v, False) for v in link.visuals] + [(c, True) for c in link.collisions]
        for part, collision in parts:
            mesh = part.geometry.mesh
            if mesh is None:
                continue
            where = f"{urdf}: link '{link.name}': mesh {_short(mesh.filename)}"
            path = resolve_mesh(mesh.filename, urdf.parent, package_dirs)
            if path is None:
                raise ModelError(f"{where} not found")
            in_package = any(path.is_relative_to(r) for r in installed)
            if not (in_package or path.is_relative_to(allowed)):
                raise ModelError(f"{where} lies outside the URDF's folder ({allowed}) and the "
                                 "installed model packages; ffplan reads meshes only there")
            if path.suffix.lower() not in MESH_SUFFIXES:
                raise ModelError(f"{where} is not an STL, OBJ or DAE file")
            _check_scale(mesh.scale, where)
            if not in_package:
                check_mesh_file(path, where, volume=collision)
            refs.append(MeshRef(mesh, link.name, path, in_package))
    return refs


def check_mesh_file(path: Path, where: str, volume: bool = False) -> None:
    """A file coal parses as a mesh of finite triangles (spanning a volume if ``volume``).

    Raises:
        ModelError: ``where`` and what is wrong (never the file's content).
    """
    with quiet_stderr():
        try:
            mesh = coal.MeshLoader().load(str(path), np.ones(3))
        except Exception as err:  # noqa: BLE001 - assimp's errors come as long C++ text
            raise ModelError(f"{where} is not a mesh (it does not parse as STL, OBJ or DAE)"
                             ) from err
    if path.suffix.lower() == ".dae" and _dae_images(path):
        raise ModelError(f"{where} names image files (<library_images>), which a replay would "
                         "embed and ffplan neither checks nor copies: use a DAE without "
                         "images, or an STL or OBJ")
    vertices = np.asarray(mesh.vertices(), dtype=float).reshape(-1, 3)
    if mesh.num_tris < 1 or not np.all(np.isfinite(vertices)):
        raise ModelError(f"{where} holds no triangle of finite vertices")
    if volume and (len(vertices) < 4 or np.linalg.matrix_rank(
            vertices - vertices.mean(axis=0), tol=1e-12 * max(1.0, np.abs(vertices).max())) < 3):
        raise ModelError(f"{where} is flat (all its vertices lie in one plane); a collision "
                         "mesh needs a volume (its convex hull is used)")


def _check_scale(scale: float | np.ndarray | None, where: str) -> None:
    """A mesh's ``scale``: three finite numbers, none zero (a flat hull crashed coal's Qhull)."""
    values = np.ones(3) if scale is None else np.atleast_1d(np.asarray(scale, dtype=float))
    if values.shape != (3,) or not np.all(np.isfinite(values)) or np.any(values == 0.0):
        raise ModelError(f"{where}: scale must be three finite numbers, none of them zero")


def _dae_images(path: Path) -> bool:
    """Whether a Collada file names images (the replay reads and embeds every one)."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return True  # assimp read it, the replay's XML reader would not: refuse it too
    return any(el.tag.endswith("init_from") for lib in root.iter()
               if lib.tag.endswith("library_images") for el in lib.iter())


def _short(uri: str) -> str:
    return repr(uri if len(uri) <= 120 else uri[:117] + "...")
