"""A run directory read back, confined to the run directory's own files.

``verify``, ``replay`` and ``figures`` read only what the run directory holds (its
``summary.json``, ``trajectory.csv``, ``scenario.toml``, ``trees.npz``, ``model.urdf`` and the
mesh copies under ``meshes/``) and the model files the planner used from the installed packages
(``package://`` meshes of ffplan's bundled models and example-robot-data, or a bundled model by
name in run directories of older ffplan versions). Anything else, a file that is a symlink
leading out of the run directory or that a crafted ``scenario.toml`` or ``model.urdf`` names,
``/etc/passwd`` or a private key dressed up as a mesh, is refused before it is read, so no
report or replay page can ever carry it. Messages name the file and where in it, never its text.
"""

from __future__ import annotations

import os
import stat
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from ffplan.errors import FfplanError, ModelError, OutputError
from ffplan.robot.bundled import BUNDLED_MODELS, package_dirs
from ffplan.robot.mesh_refs import mesh_refs
from ffplan.robot.urdf_doc import read_urdf
from ffplan.scenario import Scenario, parse_scenario, read_toml

#: the largest file read from a run directory (bytes): trajectory.csv (about 25 bytes a value),
#: then the small ones
MAX_FILE_BYTES = {"trajectory.csv": 1 << 30, "summary.json": 64 << 20, "scenario.toml": 64 << 20}
#: the most vertices per tree read from trees.npz (40 times the paper's 50,000)
MAX_TREE_VERTICES = 2_000_000


def run_file(outdir: Path, name: str) -> Path:
    """The file ``name`` of a run directory (symlinks resolved), confined to the directory.

    Raises:
        OutputError: the file, or a symlink on the way to it, leads out of the run directory,
            or it is not a regular file, or is larger than its MAX_FILE_BYTES.
    """
    path = Path(outdir) / name
    real = path.resolve()
    if not real.is_relative_to(Path(outdir).resolve()):
        raise OutputError(f"{path}: a symlink that leads out of the run directory; verify, "
                          "replay and figures read only the run directory's own files")
    if not real.is_file():
        raise OutputError(f"{path}: not a regular file")
    limit = MAX_FILE_BYTES.get(name)
    if limit is not None and real.stat().st_size > limit:
        raise OutputError(f"{path}: larger than the {limit >> 20} MiB ffplan reads")
    return real


def read_run_bytes(outdir: Path, name: str) -> bytes:
    """The bytes of a run directory's file (:func:`run_file`), at most its MAX_FILE_BYTES.

    Raises:
        OutputError: outside the run directory, not a regular file, too large or unreadable.
    """
    real = run_file(outdir, name)
    limit = MAX_FILE_BYTES[name]
    try:  # no symlink is followed at open (one swapped in after the check is refused)
        fd = os.open(real, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
        with os.fdopen(fd, "rb") as fh:
            info = os.fstat(fh.fileno())
            if not stat.S_ISREG(info.st_mode) or info.st_size > limit:
                raise OutputError(f"{Path(outdir) / name}: not a regular file of at most "
                                  f"{limit >> 20} MiB")
            return fh.read(limit + 1)
    except OSError as err:
        raise OutputError(f"{Path(outdir) / name}: cannot be read: {err.strerror or err}"
                          ) from err


def load_run_scenario(outdir: Path) -> Scenario:
    """The scenario.toml of a run directory, every file it names checked first.

    Raises:
        OutputError: a file outside the run directory (or the installed model packages) is
            named, or the scenario does not load.
    """
    outdir = Path(outdir)
    path = outdir / "scenario.toml"
    run_file(outdir, "scenario.toml")
    try:
        data = read_toml(path, "scenario")
        _check_files(outdir, path, data)
        return parse_scenario(data, path)
    except OutputError:
        raise
    except FfplanError as err:
        raise OutputError(f"{outdir} is not a usable run directory: {err}") from err


def _inside(outdir: Path, path: Path) -> bool:
    return path.resolve().is_relative_to(outdir.resolve())


def _check_files(outdir: Path, where: Path, data: dict[str, Any]) -> None:
    robot = data.get("robot", {})
    robot = robot if isinstance(robot, dict) else {}
    urdf = robot.get("urdf")
    if isinstance(urdf, str):
        target = outdir / urdf
        if not _inside(outdir, target):
            raise OutputError(f"{where}: [robot] urdf: {urdf} lies outside the run directory; "
                              "a run directory uses its own model.urdf")
        check_model_meshes(outdir, target)
    elif robot.get("model") not in BUNDLED_MODELS:
        raise OutputError(f"{where}: [robot]: a run directory names its model.urdf (or a "
                          "bundled model)")
    obstacles = data.get("obstacles", [])
    for k, item in enumerate(obstacles if isinstance(obstacles, list) else []):
        file = item.get("file") if isinstance(item, dict) else None
        if isinstance(file, str) and not _inside(outdir, outdir / file):
            raise OutputError(f"{where}: [obstacles #{k + 1}] file: {file} lies outside the "
                              "run directory; a run directory holds copies of its meshes")


def check_model_meshes(outdir: Path, urdf: Path) -> None:
    """Every mesh of a run directory's URDF is a mesh file inside it or an installed package.

    Raises:
        OutputError: a mesh reference points elsewhere, is not an STL/OBJ/DAE file or does not
            parse as one.
    """
    try:
        mesh_refs(read_urdf(urdf), [str(urdf.parent), *package_dirs()], tree=outdir)
    except ModelError as err:
        raise OutputError(str(err)) from err


def read_trees(outdir: Path, state_dim: int) -> tuple[list[tuple[np.ndarray, np.ndarray]],
                                                     tuple[int, ...]]:
    """The trees of trees.npz, as (states, parents), and the connecting pair.

    The array headers are checked before anything is loaded: at most MAX_TREE_VERTICES per
    tree, ``state_dim`` columns, no object arrays; then parents are checked to form a tree
    (−1 at the root, every other parent an earlier vertex) and the pair to index its trees.

    Returns:
        ([], ()) when the run directory has no trees.npz.

    Raises:
        OutputError: the file leads outside the run directory or is not such an archive.
    """
    where = Path(outdir) / "trees.npz"
    if not (where.exists() or where.is_symlink()):
        return [], ()
    path = run_file(outdir, "trees.npz")
    try:
        with zipfile.ZipFile(path) as archive:
            shapes = _npy_shapes(archive, where)
        if int(np.prod(shapes.get("pair", ()))) > 2:
            raise OutputError(f"{where}: pair holds more than 2 vertex indices")
        names = [k for k in "ab" if f"{k}_states" in shapes]
        for k in names:
            n = _tree_size(shapes, k, state_dim, where)
            if n > MAX_TREE_VERTICES:
                raise OutputError(f"{where}: tree {k.upper()} has {n} vertices; ffplan reads "
                                  f"at most {MAX_TREE_VERTICES} per tree")
        with np.load(path, allow_pickle=False) as npz:
            trees = [(np.asarray(npz[f"{k}_states"], dtype=float),
                      np.asarray(npz[f"{k}_parents"])) for k in names]
            pair = tuple(int(i) for i in np.asarray(npz["pair"]).reshape(-1)[:2]) \
                if "pair" in shapes else ()
    except OutputError:
        raise
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as err:
        raise OutputError(f"{where}: not an ffplan trees archive ({type(err).__name__})"
                          ) from err
    _check_tree_links(trees, pair, where)
    return trees, pair


def _npy_shapes(archive: zipfile.ZipFile, where: Path) -> dict[str, tuple[int, ...]]:
    """The shape of every .npy member from its header alone; object arrays refused."""
    members = archive.infolist()
    if len(members) > 32:
        raise OutputError(f"{where}: {len(members)} members; an ffplan archive has at most 8")
    shapes: dict[str, tuple[int, ...]] = {}
    for info in members:
        with archive.open(info) as fh:
            version = np.lib.format.read_magic(fh)
            read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                    else np.lib.format.read_array_header_2_0)
            shape, _, dtype = read(fh)
        if dtype.hasobject:
            raise OutputError(f"{where}: {info.filename} holds objects, not numbers")
        shapes[info.filename.removesuffix(".npy")] = tuple(int(s) for s in shape)
    return shapes


def _tree_size(shapes: dict[str, tuple[int, ...]], k: str, state_dim: int, where: Path) -> int:
    states, parents = shapes[f"{k}_states"], shapes.get(f"{k}_parents")
    if len(states) != 2 or states[1] != state_dim or parents != (states[0],):
        raise OutputError(f"{where}: {k}_states must be (N, {state_dim}) and {k}_parents (N,) "
                          f"for this run's model; got {states} and {parents}")
    return states[0]


def _check_tree_links(trees: list[tuple[np.ndarray, np.ndarray]], pair: tuple[int, ...],
                      where: Path) -> None:
    for k, (states, parents) in zip("AB", trees, strict=False):
        n = len(parents)
        ok = parents.dtype.kind in "iu" and n > 0 and parents[0] == -1 and bool(np.all(
            (parents[1:] >= 0) & (parents[1:] < np.arange(1, n))))
        if not ok or not np.all(np.isfinite(states)):
            raise OutputError(f"{where}: tree {k} is not a tree of finite states (its root's "
                              "parent is −1, every other vertex's an earlier vertex)")
    for i, (index, (_, parents)) in enumerate(zip(pair, trees, strict=False)):
        if not -1 <= index < len(parents):
            raise OutputError(f"{where}: pair[{i}] = {index} is not a vertex of tree "
                              f"{'AB'[i]} ({len(parents)} vertices)")
