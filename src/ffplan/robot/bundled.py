"""Where the bundled chaser models and the example-robot-data meshes live."""

from __future__ import annotations

import site
import sys
from dataclasses import dataclass
from pathlib import Path

from ffplan.bases import FREE_FLYER, PLANAR, BaseKind


@dataclass(frozen=True)
class BundledModel:
    """A chaser shipped with ffplan.

    Attributes:
        urdf: file name inside the models directory.
        kind: the base kind of its root joint.
        end_effector: name of the end-effector frame.
    """

    urdf: str
    kind: BaseKind
    end_effector: str


BUNDLED_MODELS: dict[str, BundledModel] = {
    "paper_planar_2dof": BundledModel("paper_planar_2dof.urdf", PLANAR, "end_effector"),
    "ur5_chaser": BundledModel("ur5_chaser.urdf", FREE_FLYER, "tool0"),
    "panda_chaser": BundledModel("panda_chaser.urdf", FREE_FLYER, "panda_hand_tcp"),
    "xarm7_chaser": BundledModel("xarm7_chaser.urdf", FREE_FLYER, "link_eef"),
    "ur10_chaser": BundledModel("ur10_chaser.urdf", FREE_FLYER, "tool0"),
    "z1_chaser": BundledModel("z1_chaser.urdf", FREE_FLYER, "gripperStator"),
}


def models_dir() -> Path:
    """Directory holding the bundled URDFs, scenarios and campaigns.

    A wheel carries them inside the package; an editable install reads the repository's
    top-level ``models/``.
    """
    here = Path(__file__).resolve().parent.parent
    packaged = here / "_bundled_models"
    if packaged.is_dir():
        return packaged
    return here.parent.parent / "models"


def example_robot_data_dir() -> Path | None:
    """The ``robots/`` directory of example-robot-data (meshes for ``package://`` URIs)."""
    roots = [Path(p) for p in site.getsitepackages()]
    roots += [Path(site.getusersitepackages()), Path(sys.prefix) / "lib"]
    for root in roots:
        candidate = root / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if candidate.is_dir():
            return candidate
    return None


def package_dirs() -> list[str]:
    """Search paths that resolve ``package://`` mesh URIs offline."""
    dirs = [str(models_dir())]
    erd = example_robot_data_dir()
    if erd is not None:
        dirs.append(str(erd))
    return dirs
