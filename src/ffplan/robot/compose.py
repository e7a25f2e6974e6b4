"""Compose a chaser URDF: a satellite body carrying a stock arm (example-robot-data or any URDF).

The written file has the satellite as its root link (origin at the satellite centre of mass),
the arm's base attached to it by the fixed joint ``arm_mount``, gripper fingers frozen and
continuous joints bounded, so that :func:`ffplan.robot.load_chaser` accepts it.
"""

from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffplan.errors import ModelError
from ffplan.robot.bundled import example_robot_data_dir, package_dirs

Vec3 = tuple[float, float, float]

#: Limits (rad) given to continuous joints, which the planner needs bounded.
CONTINUOUS_LIMIT = 2.0 * math.pi
#: Movable joints frozen by default: names matching this, or mimic joints.
FINGER_PATTERN = re.compile(r"finger|gripper", re.IGNORECASE)
#: Elements kept from the arm file (gazebo, transmission, ros2_control... are dropped).
_KEPT_TAGS = ("link", "joint", "material")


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
    root = _parse(Path(path))
    return sum(float(m.get("value", 0.0)) for m in root.findall("link/inertial/mass"))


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
    :func:`ffplan.robot.bundled.package_dirs` resolves); relative mesh paths become absolute.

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
            that cannot be found.
    """
    source = arm_urdf(arm)
    src = _parse(source)
    links = {link.get("name", ""): link for link in src.findall("link")}
    joints = src.findall("joint")
    if "satellite" in links or any(j.get("name") == "arm_mount" for j in joints):
        raise ModelError(f"{source} already has a link 'satellite' or a joint 'arm_mount'")
    children = {_ref(j, "child") for j in joints}
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        raise ModelError(f"{source} must have exactly one root link, found {roots}")
    xyz = mount_xyz if mount_xyz is not None else (0.0, 0.0, satellite.size[2] / 2.0)
    mount = pin.SE3(pin.rpy.rpyToMatrix(np.array(mount_rpy, dtype=float)), np.array(xyz, float))
    arm_root = roots[0]
    dropped: set[tuple[str, str | None]] = set()
    below = [j for j in joints if _ref(j, "parent") == arm_root]
    if _is_dummy(links[arm_root]) and len(below) == 1 and below[0].get("type") == "fixed":
        mount = mount * _origin(below[0])
        dropped = {("link", arm_root), ("joint", below[0].get("name"))}
        arm_root = _ref(below[0], "child")

    movable = [j.get("name", "") for j in joints if j.get("type") != "fixed"]
    if freeze_joints is None:
        frozen = [
            j.get("name", "")
            for j in joints
            if j.get("type") != "fixed"
            and (FINGER_PATTERN.search(j.get("name", "")) or j.find("mimic") is not None)
        ]
    else:
        unknown = [n for n in freeze_joints if n not in movable]
        if unknown:
            raise ModelError(
                f"cannot freeze {unknown}: not movable joints of {source}; movable joints are:"
                f" {', '.join(movable)}"
            )
        frozen = list(freeze_joints)

    out = ET.Element("robot", {"name": name or f"{Path(str(arm)).stem}_chaser"})
    out.append(ET.Comment(_header(arm, source, satellite, mount, frozen)))
    out.append(_satellite_link(satellite))
    mount_joint = ET.SubElement(out, "joint", {"name": "arm_mount", "type": "fixed"})
    ET.SubElement(mount_joint, "parent", {"link": "satellite"})
    ET.SubElement(mount_joint, "child", {"link": arm_root})
    _set_origin(mount_joint, mount)
    for element in src:
        if element.tag not in _KEPT_TAGS or (element.tag, element.get("name")) in dropped:
            continue
        if element.tag == "joint":
            _fix_joint(element, element.get("name", "") in frozen, source)
        elif element.tag == "link":
            for mesh in element.iter("mesh"):
                mesh.set("filename", _mesh_uri(mesh.get("filename", ""), source))
        out.append(element)
    ET.indent(out, space="  ")
    path = Path(output).expanduser().resolve()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        ET.ElementTree(out).write(path, encoding="utf-8", xml_declaration=True)
    except OSError as err:
        raise ModelError(f"cannot write the chaser URDF {path}: {err}") from err
    return path


def _parse(path: Path) -> ET.Element:
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise ModelError(f"cannot parse URDF {path}: {err}") from err
    if root.tag != "robot":
        raise ModelError(f"{path} is not a URDF: root element <{root.tag}>, expected <robot>")
    return root


def _ref(joint: ET.Element, tag: str) -> str:
    node = joint.find(tag)
    if node is None or not node.get("link"):
        raise ModelError(f"joint '{joint.get('name')}' has no <{tag} link=...>")
    return node.get("link", "")


def _is_dummy(link: ET.Element) -> bool:
    mass = link.find("inertial/mass")
    massless = mass is None or float(mass.get("value", 0.0)) == 0.0
    return massless and link.find("visual") is None and link.find("collision") is None


def _floats(text: str | None) -> np.ndarray:
    try:
        values = np.array([float(v) for v in (text or "0 0 0").split()], dtype=float)
    except ValueError as err:
        raise ModelError(f"bad vector '{text}' in a joint of the arm URDF: {err}") from err
    if values.shape != (3,):
        raise ModelError(f"bad vector '{text}' in a joint of the arm URDF: expected 3 numbers")
    return values


def _origin(joint: ET.Element) -> pin.SE3:
    node = joint.find("origin")
    if node is None:
        return pin.SE3.Identity()
    return pin.SE3(pin.rpy.rpyToMatrix(_floats(node.get("rpy"))), _floats(node.get("xyz")))


def _set_origin(joint: ET.Element, pose: pin.SE3) -> None:
    node = joint.find("origin")
    if node is None:
        node = ET.SubElement(joint, "origin")
    node.set("xyz", " ".join(f"{v:.12g}" for v in pose.translation))
    node.set("rpy", " ".join(f"{v:.12g}" for v in pin.rpy.matrixToRpy(pose.rotation)))


def _fix_joint(joint: ET.Element, freeze: bool, source: Path) -> None:
    kind = joint.get("type")
    limit = joint.find("limit")
    if freeze:
        lo, hi = (0.0, 0.0)
        if limit is not None and kind != "continuous":
            lo, hi = (float(limit.get(k, 0.0)) for k in ("lower", "upper"))
        q = min(max(0.0, lo), hi)
        if q != 0.0:
            axis_node = joint.find("axis")
            axis = _floats("1 0 0" if axis_node is None else axis_node.get("xyz"))
            twist = np.zeros(6)  # the joint's motion at q (linear, angular), baked into origin
            start = 0 if kind == "prismatic" else 3
            twist[start : start + 3] = axis / np.linalg.norm(axis) * q
            _set_origin(joint, _origin(joint) * pin.exp6(pin.Motion(twist)))
        joint.set("type", "fixed")
        for tag in ("limit", "axis", "mimic", "dynamics", "calibration", "safety_controller"):
            for node in joint.findall(tag):
                joint.remove(node)
    elif kind == "continuous":
        joint.set("type", "revolute")
        limit = limit if limit is not None else ET.SubElement(joint, "limit")
        limit.set("lower", f"{-CONTINUOUS_LIMIT:.12g}")
        limit.set("upper", f"{CONTINUOUS_LIMIT:.12g}")
        limit.set("effort", limit.get("effort", "100"))
        limit.set("velocity", limit.get("velocity", "1"))
    elif kind not in ("fixed", "revolute", "prismatic"):
        raise ModelError(
            f"joint '{joint.get('name')}' of {source} is {kind}; an arm may have revolute,"
            " prismatic, continuous and fixed joints (freeze it with freeze_joints)"
        )


def _mesh_uri(uri: str, source: Path) -> str:
    """Keep a mesh URI that resolves offline: package URIs through package_dirs()."""
    if uri.startswith("package://"):
        parts = uri[len("package://") :].split("/")
        dirs = [Path(d) for d in package_dirs()]
        for i in range(len(parts) - 1):
            rest = "/".join(parts[i:])
            if any((d / rest).is_file() for d in dirs):
                return f"package://{rest}"
        raise ModelError(
            f"mesh {uri} of {source} is not found under the package directories"
            f" {', '.join(map(str, dirs))}"
        )
    if uri.startswith("file://") or Path(uri).is_absolute():
        return uri
    path = (source.parent / uri).resolve()
    if not path.is_file():
        raise ModelError(f"mesh {uri} of {source} not found (looked for {path})")
    return str(path)


def _satellite_link(body: SatelliteBody) -> ET.Element:
    link = ET.Element("link", {"name": "satellite"})
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", {"xyz": "0 0 0", "rpy": "0 0 0"})
    ET.SubElement(inertial, "mass", {"value": f"{body.mass:.12g}"})
    ixx, iyy, izz = body.inertia_diagonal
    moments = {"ixx": ixx, "ixy": 0.0, "ixz": 0.0, "iyy": iyy, "iyz": 0.0, "izz": izz}
    ET.SubElement(inertial, "inertia", {k: f"{v:.12g}" for k, v in moments.items()})
    size = " ".join(f"{s:.12g}" for s in body.size)
    for tag in ("visual", "collision"):
        node = ET.SubElement(link, tag)
        ET.SubElement(ET.SubElement(node, "geometry"), "box", {"size": size})
        if tag == "visual":
            material = ET.SubElement(node, "material", {"name": "satellite_gold"})
            ET.SubElement(material, "color", {"rgba": "0.85 0.7 0.25 1"})
    return link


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
