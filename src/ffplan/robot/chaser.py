"""Loading a chaser (satellite + arm) from URDF with a floating root joint."""

from __future__ import annotations

import contextlib
import io
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.errors import ModelError
from ffplan.robot.bundled import BUNDLED_MODELS, models_dir, package_dirs

BaseKind = Literal["planar", "free-flyer"]

#: Joint types the planner's kinematics handle (one position and one velocity coordinate).
SUPPORTED_JOINTS = (
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelPrismaticUnaligned",
)


@dataclass
class ChaserModel:
    """A satellite-manipulator system: Pinocchio model, collision geometry and metadata.

    Attributes:
        model: Pinocchio model with the floating root as joint 1 and zero gravity.
        collision_model: coal collision geometry of the links (from the URDF).
        visual_model: visual geometry (for replays).
        base: ``"planar"`` (q = [x, y, cos ψ, sin ψ, θ]) or ``"free-flyer"``
            (q = [x, y, z, qx, qy, qz, qw, θ]); base velocities are in the base frame.
        end_effector_frame: name of the end-effector frame.
        urdf_path: absolute path of the URDF that was loaded.
        joint_names: arm joints in the order of θ.
    """

    model: pin.Model
    collision_model: pin.GeometryModel
    visual_model: pin.GeometryModel
    base: BaseKind
    end_effector_frame: str
    urdf_path: Path
    joint_names: list[str]
    package_dirs: list[str] = field(default_factory=list)

    @property
    def n_joints(self) -> int:
        """Number of arm joints n."""
        return self.model.nv - self.nv_base

    @property
    def nq_base(self) -> int:
        """Configuration coordinates of the root joint (4 planar, 7 free-flyer)."""
        return 4 if self.base == "planar" else 7

    @property
    def nv_base(self) -> int:
        """Velocity coordinates of the root joint (3 planar, 6 free-flyer)."""
        return 3 if self.base == "planar" else 6

    @property
    def n_attitude(self) -> int:
        """Attitude coordinates at the interface: planar yaw (1) or ZYX Euler (3)."""
        return 1 if self.base == "planar" else 3

    @property
    def ee_frame_id(self) -> int:
        """Pinocchio frame index of the end effector."""
        return int(self.model.getFrameId(self.end_effector_frame))

    @property
    def lower_limits(self) -> FloatArray:
        """Lower joint limits of the arm (rad or m)."""
        return np.asarray(self.model.lowerPositionLimit[self.nq_base :], dtype=float)

    @property
    def upper_limits(self) -> FloatArray:
        """Upper joint limits of the arm (rad or m)."""
        return np.asarray(self.model.upperPositionLimit[self.nq_base :], dtype=float)

    @property
    def total_mass(self) -> float:
        """Mass of the whole system (kg)."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    @property
    def base_mass(self) -> float:
        """Mass of the satellite body (kg), including links rigidly fixed to it."""
        return float(self.model.inertias[1].mass)

    @property
    def base_inertia(self) -> FloatArray:
        """Rotational inertia of the satellite about its centre of mass (kg·m²)."""
        return np.array(self.model.inertias[1].inertia, dtype=float)

    def neutral_q(self, theta: FloatArray | None = None) -> FloatArray:
        """Configuration with the base at the origin (identity attitude) and joints θ."""
        q = np.array(pin.neutral(self.model), dtype=float)
        if theta is not None:
            q[self.nq_base :] = theta
        return q


def _root_joint(base: BaseKind) -> pin.JointModel:
    return pin.JointModelPlanar() if base == "planar" else pin.JointModelFreeFlyer()


def resolve_model(name_or_path: str | os.PathLike[str]) -> tuple[Path, BaseKind | None, str | None]:
    """Turn a bundled model name or a URDF path into (path, default base, default frame).

    Raises:
        ModelError: the name is not a bundled model and no such file exists.
    """
    text = str(name_or_path)
    if text in BUNDLED_MODELS:
        entry = BUNDLED_MODELS[text]
        path = models_dir() / entry.urdf
        if not path.is_file():
            raise ModelError(f"bundled model '{text}' is missing its URDF {path}")
        return path, entry.base, entry.end_effector  # type: ignore[return-value]
    path = Path(text).expanduser()
    if path.suffix.lower() != ".urdf" and not path.exists():
        raise ModelError(
            f"unknown model '{text}'; bundled models are: {', '.join(sorted(BUNDLED_MODELS))}"
            " (or give the path of a URDF file)"
        )
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}")
    return path.resolve(), None, None


def load_chaser(
    name_or_path: str | os.PathLike[str],
    *,
    base: BaseKind | None = None,
    end_effector: str | None = None,
    base_mass: float | None = None,
    base_inertia: float | FloatArray | None = None,
    load_visuals: bool = True,
) -> ChaserModel:
    """Load a chaser from a bundled name or a URDF path, with a floating root joint.

    Args:
        name_or_path: bundled model name (``paper_planar_2dof``, ...) or URDF path.
        base: root joint kind; default: the bundled model's, else ``"planar"`` when the file
            name contains "planar" and ``"free-flyer"`` otherwise.
        end_effector: end-effector frame; default: the bundled model's, else the last frame.
        base_mass: replaces the satellite mass (kg), keeping its centre of mass (Table V).
        base_inertia: replaces the satellite inertia about its CoM (kg·m²): a scalar about z
            (planar), three principal moments or a 3×3 matrix.
        load_visuals: also build the visual geometry (needed for replays only).

    Raises:
        ModelError: file missing or unparsable, unknown frame, root that cannot float,
            unsupported joint types.
    """
    path, default_base, default_ee = resolve_model(name_or_path)
    kind: BaseKind = base or default_base or ("planar" if "planar" in path.name else "free-flyer")
    if kind not in ("planar", "free-flyer"):
        raise ModelError(f"unknown base kind '{kind}'; valid: planar, free-flyer")
    dirs = [str(path.parent), *package_dirs()]
    try:
        with contextlib.redirect_stderr(io.StringIO()):
            model = pin.buildModelFromUrdf(str(path), _root_joint(kind))
    except Exception as err:  # pinocchio raises ValueError/RuntimeError with long C++ text
        raise ModelError(f"cannot parse URDF {path}: {str(err).splitlines()[0]}") from err
    _check_floating(model, path, kind)
    model.gravity.setZero()
    try:
        collision = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION, package_dirs=dirs)
        visual = (
            pin.buildGeomFromUrdf(model, str(path), pin.VISUAL, package_dirs=dirs)
            if load_visuals
            else pin.GeometryModel()
        )
    except Exception as err:
        raise ModelError(f"cannot load the geometry of {path}: {str(err).splitlines()[0]}") from err

    frame = end_effector or default_ee or model.frames[len(model.frames) - 1].name
    if not model.existFrame(frame):
        names = ", ".join(f.name for f in model.frames if f.name not in ("universe",))
        raise ModelError(f"unknown frame '{frame}' in {path}; frames are: {names}")
    nqb = 4 if kind == "planar" else 7
    joint_names = [model.names[j] for j in range(2, model.njoints)]
    chaser = ChaserModel(
        model=model,
        collision_model=collision,
        visual_model=visual,
        base=kind,
        end_effector_frame=frame,
        urdf_path=path.resolve(),
        joint_names=joint_names,
        package_dirs=dirs,
    )
    _check_limits(chaser, nqb, path)
    if base_mass is not None or base_inertia is not None:
        set_base_inertia(chaser, base_mass, base_inertia)
    return chaser


def _check_floating(model: pin.Model, path: Path, kind: BaseKind) -> None:
    if model.njoints < 3:
        raise ModelError(f"{path} has no arm joint: a chaser needs at least one actuated joint")
    if model.inertias[1].mass <= 0.0:
        raise ModelError(
            f"the root link of {path} ('{model.frames[2].name}') has no mass: its root must be"
            " the satellite body (a link with inertial mass) so that it can float"
        )
    for j in range(2, model.njoints):
        short = model.joints[j].shortname()
        if short not in SUPPORTED_JOINTS:
            raise ModelError(
                f"joint '{model.names[j]}' of {path} is {short}; supported arm joints are"
                " revolute and prismatic (continuous joints: give them limits)"
            )
    if kind == "planar":
        for j in range(2, model.njoints):
            if model.joints[j].shortname() != "JointModelRZ":
                raise ModelError(
                    f"joint '{model.names[j]}' of {path} does not turn about z; a planar base"
                    " needs every arm joint to be revolute about z"
                )


def _check_limits(chaser: ChaserModel, nqb: int, path: Path) -> None:
    lo, hi = chaser.lower_limits, chaser.upper_limits
    bad = [n for n, a, b in zip(chaser.joint_names, lo, hi, strict=True) if not a < b]
    if bad or not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ModelError(f"joints {bad or chaser.joint_names} of {path} need finite limits")


def set_base_inertia(
    chaser: ChaserModel,
    mass: float | None = None,
    inertia: float | FloatArray | None = None,
) -> None:
    """Replace the satellite's mass and/or rotational inertia about its CoM, in place.

    Args:
        chaser: model to modify.
        mass: new mass (kg), > 0.
        inertia: planar: scalar I_zz; 3D: three principal moments or a 3×3 matrix (kg·m²).
    """
    body = chaser.model.inertias[1]
    new_mass = float(body.mass if mass is None else mass)
    if not new_mass > 0.0:
        raise ModelError(f"base_mass must be > 0, got {mass}")
    rot = np.array(body.inertia, dtype=float)
    if inertia is not None:
        arr = np.asarray(inertia, dtype=float)
        if arr.ndim == 0:
            if chaser.base != "planar":
                raise ModelError("base_inertia: a 3D base needs [Ixx, Iyy, Izz] or a 3×3 matrix")
            rot[2, 2] = float(arr)
        elif arr.shape == (3,):
            rot = np.diag(arr)
        elif arr.shape == (3, 3):
            rot = arr
        else:
            raise ModelError(f"base_inertia: expected a scalar, 3 values or 3×3, got {arr.shape}")
        if np.any(np.linalg.eigvalsh(0.5 * (rot + rot.T)) <= 0.0):
            raise ModelError("base_inertia must be positive definite")
    chaser.model.inertias[1] = pin.Inertia(new_mass, np.array(body.lever), rot)
