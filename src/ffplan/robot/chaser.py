"""Loading a chaser (satellite + arm) from URDF with a floating root joint."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffplan._quiet import quiet_stderr
from ffplan._types import FloatArray
from ffplan.bases import FREE_FLYER, PLANAR, BaseKind, base_kind
from ffplan.errors import ModelError
from ffplan.robot.bundled import BUNDLED_MODELS, models_dir, package_dirs
from ffplan.robot.inertia import apply_base_overrides, set_base_inertia
from ffplan.robot.urdf_check import check_bodies, check_urdf

__all__ = ["ChaserModel", "apply_base_overrides", "detect_base", "frame_index", "load_chaser",
           "resolve_model", "root_joint", "set_base_inertia"]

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
        kind: the base kind: planar (q = [x, y, cos ψ, sin ψ, θ]) or free-flyer
            (q = [x, y, z, qx, qy, qz, qw, θ]); base velocities are in the base frame.
        end_effector_frame: name of the end-effector frame.
        urdf_path: absolute path of the URDF that was loaded.
        joint_names: arm joints in the order of θ.
    """

    model: pin.Model
    collision_model: pin.GeometryModel
    visual_model: pin.GeometryModel
    kind: BaseKind
    end_effector_frame: str
    urdf_path: Path
    joint_names: list[str]
    package_dirs: list[str] = field(default_factory=list)

    @property
    def base(self) -> str:
        """The base kind's interface name (``planar`` or ``free-flyer``)."""
        return self.kind.name

    @property
    def n_joints(self) -> int:
        """Number of arm joints n."""
        return self.model.nv - self.nv_base

    @property
    def nq_base(self) -> int:
        """Configuration coordinates of the root joint (4 planar, 7 free-flyer)."""
        return self.kind.layout.nq

    @property
    def nv_base(self) -> int:
        """Velocity coordinates of the root joint (3 planar, 6 free-flyer)."""
        return self.kind.layout.nv

    @property
    def n_attitude(self) -> int:
        """Attitude coordinates at the interface: planar yaw (1) or ZYX Euler (3)."""
        return self.kind.io.n_interface

    @property
    def ee_frame_id(self) -> int:
        """Pinocchio frame index of the end effector (:func:`frame_index`)."""
        return frame_index(self.model, self.end_effector_frame)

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


def frame_index(model: pin.Model, name: str, where: Path | None = None) -> int:
    """The index of the frame ``name``; of several (a joint and a link), the link's.

    A URDF may give a fixed joint and its child link one name (Z1's ``gripperStator``); the
    link's body frame is the one a tool frame means.

    Raises:
        ModelError: no frame has that name.
    """
    found = [i for i, f in enumerate(model.frames) if f.name == name]
    if not found:
        names = ", ".join(dict.fromkeys(f.name for f in model.frames if f.name != "universe"))
        raise ModelError(f"unknown frame '{name}'{f' in {where}' if where else ''}; "
                         f"frames are: {names}")
    bodies = [i for i in found if model.frames[i].type == pin.FrameType.BODY]
    return (bodies or found)[0]


def root_joint(base: BaseKind | str) -> pin.JointModel:
    """Pinocchio's root joint of a base kind (planar or free flyer)."""
    return base_kind(base).layout.root_joint()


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
        return path, entry.kind, entry.end_effector
    path = Path(text).expanduser()
    try:
        exists, is_dir = path.exists(), path.is_dir()
    except OSError as err:  # a name longer than the file system allows, ...
        raise ModelError(f"URDF path {text[:80]}{'...' if len(text) > 80 else ''}: "
                         f"{err.strerror or err}") from err
    if path.suffix.lower() != ".urdf" and not exists:
        raise ModelError(
            f"unknown model '{text}'; bundled models are: {', '.join(sorted(BUNDLED_MODELS))}"
            " (or give the path of a URDF file)"
        )
    if is_dir:
        raise ModelError(f"URDF path {path} is a directory, not a file")
    if not exists:
        raise ModelError(f"URDF file not found: {path}")
    return path.resolve(), None, None


def load_chaser(
    name_or_path: str | os.PathLike[str],
    *,
    base: BaseKind | str | None = None,
    end_effector: str | None = None,
    base_mass: float | None = None,
    base_inertia: float | FloatArray | None = None,
    load_visuals: bool = True,
) -> ChaserModel:
    """Load a chaser from a bundled name or a URDF path, with a floating root joint.

    Args:
        name_or_path: bundled model name (``paper_planar_2dof``, ...) or URDF path.
        base: root joint kind; default: the bundled model's, else the one the URDF's structure
            gives (:func:`detect_base`).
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
    kind = base_kind(base or default_base or detect_base(path))
    dirs = [str(path.parent), *package_dirs()]
    check_urdf(path, dirs)
    model = _build_model(path, kind.layout.root_joint())
    _check_floating(model, path, kind)
    model.gravity.setZero()
    collision, visual = _load_geometry(model, path, dirs, load_visuals)
    frame = end_effector or default_ee or model.frames[len(model.frames) - 1].name
    frame_index(model, frame, path)
    joint_names = [model.names[j] for j in range(2, model.njoints)]
    chaser = ChaserModel(
        model=model,
        collision_model=collision,
        visual_model=visual,
        kind=kind,
        end_effector_frame=frame,
        urdf_path=path.resolve(),
        joint_names=joint_names,
        package_dirs=dirs,
    )
    _check_limits(chaser, path)
    if base_mass is not None or base_inertia is not None:
        set_base_inertia(chaser, base_mass, base_inertia)
    return chaser


def _load_geometry(
    model: pin.Model, path: Path, dirs: list[str], load_visuals: bool
) -> tuple[pin.GeometryModel, pin.GeometryModel]:
    """The collision and visual geometry of ``path`` (visual empty unless ``load_visuals``)."""
    try:
        with quiet_stderr():
            collision = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION, package_dirs=dirs)
            visual = (
                pin.buildGeomFromUrdf(model, str(path), pin.VISUAL, package_dirs=dirs)
                if load_visuals
                else pin.GeometryModel()
            )
    except Exception as err:
        raise ModelError(f"cannot load the geometry of {path}: {_first_line(err)}") from err
    return collision, visual


def _first_line(err: BaseException) -> str:
    lines = [line for line in str(err).splitlines() if line.strip()]
    return lines[0] if lines else type(err).__name__


def _build_model(path: Path, root: pin.JointModel | None = None) -> pin.Model:
    """Parse a URDF with urdfdom, its own stderr output silenced."""
    with quiet_stderr() as cpp:
        try:
            return (pin.buildModelFromUrdf(str(path)) if root is None
                    else pin.buildModelFromUrdf(str(path), root))
        except Exception as err:  # pinocchio raises ValueError/RuntimeError, long C++ text
            failure = err
    why = cpp.first_error() or _first_line(failure)
    raise ModelError(f"cannot parse URDF {path}: {why}") from failure


def _revolute_about_z(model: pin.Model, data: pin.Data, j: int) -> bool:
    """Whether joint ``j`` turns about the root frame's z axis (at the neutral pose)."""
    joint = model.joints[j]
    short = joint.shortname()
    local = {"JointModelRX": np.array([1.0, 0.0, 0.0]), "JointModelRY": np.array([0.0, 1.0, 0.0]),
             "JointModelRZ": np.array([0.0, 0.0, 1.0])}.get(short)
    if local is None and short == "JointModelRevoluteUnaligned":
        local = np.asarray(joint.extract().axis, dtype=float)
    if local is None:
        return False
    axis = np.asarray(data.oMi[j].rotation, dtype=float) @ local
    return abs(abs(float(axis[2])) - 1.0) < 1e-9


def detect_base(path: Path) -> BaseKind:
    """The root kind a URDF's structure calls for.

    Planar when every movable joint is revolute about the root link's z axis (the arm moves
    in a plane, as the paper's), free-flyer otherwise.

    Raises:
        ModelError: the URDF cannot be parsed or is refused by
            :func:`ffplan.robot.urdf_check.check_urdf`.
    """
    check_urdf(path, [str(path.parent), *package_dirs()])
    model = _build_model(path)
    check_bodies(model, path, 1)
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    joints = range(1, model.njoints)
    planar = len(joints) > 0 and all(_revolute_about_z(model, data, j) for j in joints)
    return PLANAR if planar else FREE_FLYER


def _check_floating(model: pin.Model, path: Path, kind: BaseKind) -> None:
    if model.njoints < 3:
        raise ModelError(f"{path} has no arm joint: a chaser needs at least one actuated joint")
    mass = float(model.inertias[1].mass)
    if not mass > 0.0:
        what = "has no mass" if mass == 0.0 else f"has a negative mass ({mass:g} kg)"
        raise ModelError(
            f"the root link of {path} ('{model.frames[2].name}') {what}: its root must be"
            " the satellite body (a link with a positive inertial mass) so that it can float"
        )
    check_bodies(model, path, 2)
    for j in range(2, model.njoints):
        short = model.joints[j].shortname()
        if short not in SUPPORTED_JOINTS:
            raise ModelError(
                f"joint '{model.names[j]}' of {path} is {short}; supported arm joints are"
                " revolute and prismatic (continuous joints: give them limits)"
            )
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    off_z = [model.names[j] for j in range(2, model.njoints)
             if not _revolute_about_z(model, data, j)]
    if kind.turn_axis is not None and off_z:  # a base that turns about z only
        raise ModelError(
            f"joint '{off_z[0]}' of {path} does not turn about z; a planar base"
            " needs every arm joint to be revolute about the satellite's z axis"
        )
    if kind.turn_axis is None and not off_z:  # a base free to turn about every axis
        raise ModelError(
            f"every arm joint of {path} turns about the satellite's z axis: the arm moves in a"
            " plane and could turn a free-flying satellite about z only; use base = \"planar\""
        )


def _check_limits(chaser: ChaserModel, path: Path) -> None:
    lo, hi = chaser.lower_limits, chaser.upper_limits
    names = chaser.joint_names
    infinite = [n for n, a, b in zip(names, lo, hi, strict=True)
                if not (np.isfinite(a) and np.isfinite(b))]
    if infinite:
        raise ModelError(f"joints {', '.join(infinite)} of {path} need finite limits "
                         "(continuous joints: give them <limit lower upper>)")
    crossed = [f"{n} ({a:g} ≥ {b:g})" for n, a, b in zip(names, lo, hi, strict=True)
               if not a < b]
    if crossed:
        raise ModelError(f"joints of {path} whose lower limit is not below the upper one: "
                         f"{', '.join(crossed)}")
