"""A run directory's scenario read back, confined to the run directory's own files.

``verify``, ``replay`` and ``figures`` read only what the run directory holds (its
``model.urdf``, the mesh copies under ``meshes/``) and the model files the planner used from the
installed packages (``package://`` meshes of ffplan's bundled models and example-robot-data,
or a bundled model by name in run directories of older ffplan versions). Anything else that a
crafted ``scenario.toml`` or ``model.urdf`` names, ``/etc/passwd`` or a private key dressed up
as a mesh, is refused before it is read, so a replay page can never carry it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ffplan.errors import FfplanError, ModelError, OutputError
from ffplan.robot.bundled import BUNDLED_MODELS, package_dirs
from ffplan.robot.mesh_refs import mesh_refs
from ffplan.robot.urdf_check import read_urdf
from ffplan.scenario import Scenario, parse_scenario, read_toml


def load_run_scenario(outdir: Path) -> Scenario:
    """The scenario.toml of a run directory, every file it names checked first.

    Raises:
        OutputError: a file outside the run directory (or the installed model packages) is
            named, or the scenario does not load.
    """
    outdir = Path(outdir)
    path = outdir / "scenario.toml"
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
        mesh_refs(read_urdf(urdf), urdf, [str(urdf.parent), *package_dirs()], tree=outdir)
    except ModelError as err:
        raise OutputError(str(err)) from err
