"""Compose a chaser URDF: a satellite body carrying a stock arm (example-robot-data or any URDF).

The written file has the satellite as its root link (origin at the satellite centre of mass),
the arm's base attached to it by the fixed joint ``arm_mount``, gripper fingers frozen and
continuous joints bounded, so that :func:`ffplan.robot.load_chaser` accepts it.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy

from ffplan.errors import ModelError
from ffplan.robot.bundled import example_robot_data_dir
from ffplan.robot.urdf_doc import UrdfDoc, validate
from ffplan.robot.urdf_edit import CONTINUOUS_LIMIT as CONTINUOUS_LIMIT  # re-exported
from ffplan.robot.urdf_edit import fix_joint, is_dummy_link, mesh_uri, parse_urdf

Vec3 = tuple[float, float, float]

#: Movable joints frozen by default: names matching this, or mimic joints.
FINGER_PATTERN = re.compile(r"finger|gripper", re.IGNORECASE)


@dataclass(frozen=True)
class ArmSpec:
    """An arm shipped by example-robot-data.

    Attributes:
        urdf: URDF path relative to example-robot-data's ``robots/`` directory.
        end_effector: name of the arm's end-effector (tool) frame.
    """

    urdf: str
    end_effector: str


#: Arms known by name, mapped to their example-robot-data URDF and tool frame.
KNOWN_ARMS: dict[str, ArmSpec] = {
    "ur3": ArmSpec("ur_description/urdf/ur3_robot.urdf", "tool0"),
    "ur5": ArmSpec("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": ArmSpec("ur_description/urdf/ur10_robot.urdf", "tool0"),
    "panda": ArmSpec("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "xarm7": ArmSpec("xarm_description/urdf/xarm7.urdf", "link_eef"),
    "z1": ArmSpec("z1_description/urdf/z1.urdf", "gripperStator"),
    "kinova": ArmSpec("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
    "so100": ArmSpec("so_arm_description/urdf/so100.urdf", "gripper"),
    "so101": ArmSpec("so_arm_description/urdf/so101.urdf", "gripper_frame_link"),
}


@dataclass(frozen=True)
class SatelliteBody:
    """The satellite: a rigid box whose origin is its centre of mass.

    Attributes:
        mass: mass (kg), > 0.
        size: box edge lengths along x, y, z (m), used for the visual and collision box.
        inertia: principal moments Ixx, Iyy, Izz about the CoM (kg·m²); ``None`` gives those
            of a uniform box of ``mass`` and ``size``.
    """

    mass: float = 150.0
    size: Vec3 = (1.0, 1.0, 1.0)
    inertia: Vec3 | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mass) and self.mass > 0.0):
            raise ModelError(f"satellite mass must be a finite value > 0 kg, got {self.mass}")
        if len(self.size) != 3 or not all(math.isfinite(s) and s > 0.0 for s in self.size):
            raise ModelError(f"satellite size must be three lengths > 0 m, got {self.size}")
        moments = self.inertia
        if moments is not None and not (
            len(moments) == 3 and all(math.isfinite(i) and i > 0.0 for i in moments)
        ):
            raise ModelError(f"satellite inertia must be three moments > 0 kg·m², got {moments}")

    @property
    def inertia_diagonal(self) -> Vec3:
        """Principal moments about the CoM (kg·m²): the given ones or the uniform box's."""
        return self.inertia if self.inertia is not None else box_inertia(self.mass, self.size)


def box_inertia(mass: float, size: Vec3) -> Vec3:
    """Principal moments (kg·m²) of a uniform box of ``mass`` (kg) and edges ``size`` (m)."""
    a, b, c = (float(s) ** 2 for s in size)
    return (mass * (b + c) / 12.0, mass * (a + c) / 12.0, mass * (a + b) / 12.0)


def arm_urdf(arm: str | os.PathLike[str]) -> Path:
    """Resolve a known arm name or a URDF path to an existing URDF file.

    Raises:
        ModelError: unknown name (the message lists the known ones) or missing file.
    """
    text = str(arm)
    if text in KNOWN_ARMS:
        robots = example_robot_data_dir()
        if robots is None:
            raise ModelError(f"arm '{text}' needs example-robot-data, which is not installed")
        path = robots / KNOWN_ARMS[text].urdf
    else:
        path = Path(text).expanduser()
        if path.suffix.lower() != ".urdf" and not path.exists():
            raise ModelError(
                f"unknown arm '{text}'; known arms are: {', '.join(sorted(KNOWN_ARMS))}"
                " (or give the path of a URDF file)"
            )
    if not path.is_file():
        raise ModelError(f"arm URDF file not found: {path}")
    return path.resolve()


def urdf_mass(path: str | os.PathLike[str]) -> float:
    """Sum of the ``<inertial><mass>`` values (kg) of every link of a URDF file."""
    links = parse_urdf(Path(path)).robot.links
    return sum(float(link.inertial.mass or 0.0) for link in links if link.inertial is not None)


def compose_chaser(
    arm: str | os.PathLike[str],
    output: str | os.PathLike[str],
    *,
    satellite: SatelliteBody = SatelliteBody(),  # noqa: B008 - frozen, hence safe
    mount_xyz: Vec3 | None = None,
    mount_rpy: Vec3 = (0.0, 0.0, 0.0),
    freeze_joints: list[str] | None = None,
    name: str | None = None,
) -> Path:
    """Write a chaser URDF: ``satellite`` root link + the arm on the fixed joint ``arm_mount``.

    A massless, geometry-free root of the arm (``world``) is dropped, its fixed joint folded
    into the mount pose. Mesh URIs stay ``package://`` (rewritten, if needed, to a form that
    :func:`ffplan.robot.bundled.package_dirs` resolves); other meshes are named relative to the
    output's folder, which must hold them (meshes of the installed packages: absolute).

    Args:
        arm: a name of :data:`KNOWN_ARMS` (``"ur5"``, ``"panda"``, ...) or a URDF path.
        output: URDF file to write (parent directories are created).
        satellite: mass (kg), inertia (kg·m²) and box size (m) of the satellite body.
        mount_xyz: arm base position in the satellite CoM frame (m); default: the centre of
            the box's +z face, ``(0, 0, size_z / 2)``.
        mount_rpy: arm base orientation, URDF roll-pitch-yaw (rad); ``(0, π/2, 0)`` points
            the arm's z-axis along the satellite's +x (arm on the +x face).
        freeze_joints: movable joints to turn into fixed joints (at 0, clamped to the limits);
            default: joints named like fingers/grippers and mimic joints.
        name: robot name; default ``"<arm>_chaser"``.

    Returns:
        The absolute path of the written URDF.

    Raises:
        ModelError: unknown arm, missing or unparsable file, unknown joint to freeze,
            unsupported joint type, name clash with ``satellite``/``arm_mount``, or a mesh
            that cannot be found or lies outside the output's folder.
    """
    source = arm_urdf(arm)
    src = parse_urdf(source)
    validate(src)
    arm_root = _arm_root(src)
    xyz = mount_xyz if mount_xyz is not None else (0.0, 0.0, satellite.size[2] / 2.0)
    mount = pin.SE3(pin.rpy.rpyToMatrix(np.array(mount_rpy, dtype=float)), np.array(xyz, float))
    arm_root, mount, dropped = _fold_dummy_root(src, arm_root, mount)
    frozen = _frozen_joints(src, freeze_joints)

    robot = yourdfpy.Robot(name=name or f"{Path(str(arm)).stem}_chaser")
    out = UrdfDoc(Path(output).expanduser().resolve(), yourdfpy.URDF(
        robot=robot, build_scene_graph=False, load_meshes=False,
        filename_handler=yourdfpy.filename_handler_null), dict(src.origins))
    robot.links.append(_satellite_link(out, satellite))
    robot.joints.append(_mount_joint(out, arm_root, mount))
    _copy_arm(src, out, frozen, dropped)
    return _write(out, _header(arm, source, satellite, mount, frozen))


def _arm_root(src: UrdfDoc) -> str:
    """The single root link of the arm file, checking that nothing clashes with the mount."""
    if any(link.name == "satellite" for link in src.robot.links) or any(
            j.name == "arm_mount" for j in src.robot.joints):
        raise ModelError(f"{src.path} already has a link 'satellite' or a joint 'arm_mount'")
    roots = src.root_links()
    if len(roots) != 1:
        raise ModelError(f"{src.path} must have exactly one root link, found {roots}")
    return roots[0]


def _fold_dummy_root(
    src: UrdfDoc, root: str, mount: pin.SE3
) -> tuple[str, pin.SE3, set[tuple[str, str]]]:
    """Drop a massless, geometry-free root on a single fixed joint, folding it into the mount.

    Returns:
        The link to mount, its pose in the satellite frame and the (tag, name) of the
        elements to drop.
    """
    below = [j for j in src.robot.joints if j.parent == root]
    link = next(link for link in src.robot.links if link.name == root)
    if is_dummy_link(link) and len(below) == 1 and below[0].type == "fixed":
        dropped = {("link", root), ("joint", below[0].name)}
        return below[0].child, mount * src.pose(below[0].origin), dropped
    return root, mount, set()


def _frozen_joints(src: UrdfDoc, freeze_joints: list[str] | None) -> list[str]:
    """The movable joints to freeze: ``freeze_joints`` (checked) or the fingers and mimics."""
    joints = src.robot.joints
    movable = [j.name for j in joints if j.type != "fixed"]
    if freeze_joints is None:
        return [j.name for j in joints if j.type != "fixed"
                and (FINGER_PATTERN.search(j.name) or j.mimic is not None)]
    unknown = [n for n in freeze_joints if n not in movable]
    if unknown:
        raise ModelError(
            f"cannot freeze {unknown}: not movable joints of {src.path}; movable joints are:"
            f" {', '.join(movable)}"
        )
    return list(freeze_joints)


def _mount_joint(out: UrdfDoc, arm_root: str, mount: pin.SE3) -> yourdfpy.Joint:
    """The fixed joint ``arm_mount`` from ``satellite`` to the arm's root at ``mount``."""
    return yourdfpy.Joint(name="arm_mount", type="fixed", parent="satellite", child=arm_root,
                          origin=out.set_pose(mount))


def _copy_arm(src: UrdfDoc, out: UrdfDoc, frozen: list[str],
              dropped: set[tuple[str, str]]) -> None:
    """Append the arm's links, joints and materials to ``out``, fixed up for the planner."""
    out_dir = out.path.parent
    for link in src.robot.links:
        if ("link", link.name) in dropped:
            continue
        for part in (*link.visuals, *link.collisions):
            if part.geometry.mesh is not None:
                mesh = part.geometry.mesh
                mesh.filename = mesh_uri(mesh.filename, src.path, out_dir)
        out.robot.links.append(link)
    for joint in src.robot.joints:
        if ("joint", joint.name) not in dropped:
            fix_joint(out, joint, joint.name in frozen)
            out.robot.joints.append(joint)
    out.robot.materials.extend(src.robot.materials)


def _write(out: UrdfDoc, header: str) -> Path:
    """Write the chaser ``out`` to its path (folders created); return that path."""
    path = out.path
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(out.to_xml(header), encoding="utf-8")
    except OSError as err:
        raise ModelError(f"cannot write the chaser URDF {path}: {err}") from err
    return path


def _satellite_link(out: UrdfDoc, body: SatelliteBody) -> yourdfpy.Link:
    """The root link: the satellite box, its inertia about its origin (12 digits, as written)."""
    ixx, iyy, izz = (float(f"{v:.12g}") for v in body.inertia_diagonal)
    inertial = yourdfpy.Inertial(origin=out.new_origin("0 0 0", "0 0 0"),
                                 mass=float(f"{body.mass:.12g}"),
                                 inertia=np.diag([ixx, iyy, izz]))
    size = np.array([float(f"{s:.12g}") for s in body.size])
    gold = yourdfpy.Material(name="satellite_gold",
                             color=yourdfpy.Color(rgba=np.array([0.85, 0.7, 0.25, 1.0])))
    return yourdfpy.Link(
        name="satellite", inertial=inertial,
        visuals=[yourdfpy.Visual(geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=size)),
                                 material=gold)],
        collisions=[yourdfpy.Collision(name=None,
                                       geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=size)))])


def _header(
    arm: object, source: Path, body: SatelliteBody, mount: pin.SE3, frozen: list[str]
) -> str:
    robots = example_robot_data_dir()
    if robots is not None and source.is_relative_to(robots):
        origin = f"example-robot-data {source.relative_to(robots)}"
    else:
        origin = source.name
    moments = ", ".join(f"{i:.6g}" for i in body.inertia_diagonal)
    # np.r_ is untyped (Any), which makes np.round pick its scalar overload; go
    # through np.asarray so the array overload (and list-valued tolist()) applies.
    xyz_rpy = np.asarray(np.r_[mount.translation, pin.rpy.matrixToRpy(mount.rotation)])
    pose: list[float] = np.round(xyz_rpy, 9).tolist()
    return (
        f"\n  Generated by ffplan.robot.compose.compose_chaser from {origin} (arm '{arm}').\n"
        f"  Root link 'satellite' (origin = CoM): {body.mass:g} kg, inertia diag {moments}"
        f" kg m^2, box {' x '.join(f'{s:g}' for s in body.size)} m.\n"
        f"  Fixed joint 'arm_mount': xyz {pose[:3]} m, rpy {pose[3:]} rad.\n"
        f"  Frozen joints: {', '.join(frozen) or 'none'}. Do not edit by hand: rebuild.\n"
    )
