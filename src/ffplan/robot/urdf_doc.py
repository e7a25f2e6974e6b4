"""A URDF as yourdfpy reads and writes it: the one way ffplan reads, edits and writes URDFs.

yourdfpy turns the ``<link>``, ``<joint>`` and ``<material>`` elements into its dataclasses
(:class:`yourdfpy.Robot`); ffplan checks and edits those and writes them back through
yourdfpy's writer. It is used without a scene graph and without loading any mesh
(``build_scene_graph=False``, ``load_meshes=False``): a mesh file is opened only by
:mod:`ffplan.robot.mesh_refs`, after its path has been confined.

In front of yourdfpy, the bytes are read by ffplan (size-limited), scanned for a DTD (refused:
urdfdom does not expand entities, so the file would mean one thing here and another to
Pinocchio) and parsed as plain XML: yourdfpy's own loader falls back to a *recovering* parser on
malformed XML, which would read a broken file as some other robot. An element yourdfpy cannot
read is refused naming the file and the element, never quoting its text.

What yourdfpy's writer would change is kept: an ``<origin>`` is written with its source text
(yourdfpy stores a 4×4 matrix and writes roll-pitch-yaw recomputed from it, which changes the
last bits of the placements Pinocchio builds), and a joint's ``<mimic>``, ``<calibration>`` and
``<safety_controller>`` are written (yourdfpy reads them and drops them). Numbers are written as
the shortest text that reads back to the same double. Top-level elements other than links,
joints and materials (``<gazebo>``, ``<transmission>``) are not part of the model and are not
written.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.parsers import expat

import numpy as np
import pinocchio as pin
import yourdfpy

from ffplan.errors import ModelError

#: the largest URDF file read (bytes; the bundled chasers are under 100 kB)
MAX_URDF_BYTES = 64 << 20
#: the geometries yourdfpy reads (a ``<capsule>`` it refuses; urdfdom drops it, too)
SHAPES = ("box", "cylinder", "sphere", "mesh")
#: URDF elements named in messages (any other tag is "an element", never its text)
KNOWN_TAGS = ("link", "joint", "material", "inertial", "origin", "mass", "inertia", "visual",
              "collision", "geometry", *SHAPES, "capsule", "color", "texture", "parent",
              "child", "axis", "limit", "dynamics", "mimic", "calibration", "safety_controller")
#: attributes holding numbers (tag: attribute: count, 0 for any), as yourdfpy parses them
NUMBERS: dict[str, dict[str, int]] = {
    "origin": {"xyz": 3, "rpy": 3}, "mass": {"value": 1},
    "inertia": dict.fromkeys(("ixx", "ixy", "ixz", "iyy", "iyz", "izz"), 1),
    "box": {"size": 3}, "cylinder": {"radius": 1, "length": 1}, "sphere": {"radius": 1},
    "mesh": {"scale": 0}, "color": {"rgba": 4}, "axis": {"xyz": 3},
    "limit": dict.fromkeys(("lower", "upper", "effort", "velocity"), 1),
    "mimic": {"multiplier": 1, "offset": 1}, "calibration": {"rising": 1, "falling": 1},
    "safety_controller": dict.fromkeys(
        ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"), 1),
}
#: attributes without which yourdfpy cannot read an element (or would invent a value:
#: a missing ``ixx`` becomes 1 kg·m², where urdfdom drops the whole ``<inertial>``)
REQUIRED = {"link": ("name",), "joint": ("name",), "parent": ("link",), "child": ("link",),
            "box": ("size",), "cylinder": ("radius", "length"), "sphere": ("radius",),
            "mesh": ("filename",), "inertia": tuple(NUMBERS["inertia"]), "mass": ("value",),
            "mimic": ("joint",), "texture": ("filename",)}


@dataclass
class UrdfDoc:
    """A URDF read by yourdfpy (no scene graph, no mesh loaded), with the text of its origins.

    Attributes:
        path: the file it was read from (messages name it; relative mesh URIs start there).
        urdf: yourdfpy's model; ``urdf.robot`` holds the links, joints and materials.
        origins: ``id`` of an origin matrix → (the matrix, its ``xyz`` and ``rpy`` text).
    """

    path: Path
    urdf: yourdfpy.URDF
    origins: dict[int, tuple[np.ndarray, str, str]] = field(default_factory=dict)

    @property
    def robot(self) -> yourdfpy.Robot:
        """The robot yourdfpy read: ``name``, ``links``, ``joints``, ``materials``."""
        return self.urdf.robot

    def origin_text(self, origin: np.ndarray | None) -> tuple[str, str] | None:
        """The (xyz, rpy) text ``origin`` is written with, if it was read or set as text."""
        entry = self.origins.get(id(origin))
        return (entry[1], entry[2]) if entry is not None and entry[0] is origin else None

    def pose(self, origin: np.ndarray | None) -> pin.SE3:
        """An origin as Pinocchio reads it (its text through ``pin.rpy``; identity if None)."""
        if origin is None:
            return pin.SE3.Identity()
        text = self.origin_text(origin)
        if text is None:
            return pin.SE3(np.asarray(origin[:3, :3], float), np.asarray(origin[:3, 3], float))
        xyz, rpy = (np.array([float(v) for v in t.split()], dtype=float) for t in text)
        return pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)

    def new_origin(self, xyz: str, rpy: str) -> np.ndarray:
        """A 4×4 origin matrix for the text ``xyz`` and ``rpy`` (written as that text)."""
        pose = pin.SE3(pin.rpy.rpyToMatrix(np.array([float(v) for v in rpy.split()])),
                       np.array([float(v) for v in xyz.split()]))
        matrix = np.array(pose.homogeneous, dtype=float)
        self.origins[id(matrix)] = (matrix, xyz, rpy)
        return matrix

    def set_pose(self, pose: pin.SE3) -> np.ndarray:
        """An origin matrix for ``pose``, written to 12 significant digits (roll-pitch-yaw)."""
        return self.new_origin(" ".join(f"{v:.12g}" for v in pose.translation),
                               " ".join(f"{v:.12g}" for v in pin.rpy.matrixToRpy(pose.rotation)))

    def root_links(self) -> list[str]:
        """The links that are no joint's child, in the file's order."""
        children = {j.child for j in self.robot.joints}
        return [link.name for link in self.robot.links if link.name not in children]

    def to_xml(self, comment: str | None = None) -> str:
        """The URDF text, written by yourdfpy (origins as read, ``<mimic>`` and the like kept).

        Args:
            comment: a comment to open the ``<robot>`` element with.
        """
        root = ET.fromstring(_Writer(self).write_xml_string())
        for element in root.iter():
            _tidy(element)
        if comment is not None:
            root.insert(0, ET.Comment(comment))
        ET.indent(root, space="  ")
        return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


class _Writer(yourdfpy.URDF):  # yourdfpy is untyped (Any)
    """yourdfpy's writer, with the origins' text and the ``<mimic>`` elements kept."""

    def __init__(self, doc: UrdfDoc) -> None:
        super().__init__(robot=doc.robot, build_scene_graph=False, load_meshes=False,
                         filename_handler=yourdfpy.filename_handler_null)
        self._doc = doc

    def _write_origin(self, xml_parent: Any, origin: np.ndarray | None) -> None:
        if origin is None:
            return
        text = self._doc.origin_text(origin)
        if text is None:
            pose = self._doc.pose(origin)
            text = (" ".join(map(_number, pose.translation)),
                    " ".join(map(_number, pin.rpy.matrixToRpy(pose.rotation))))
        xml_parent.append(xml_parent.makeelement("origin", {"xyz": text[0], "rpy": text[1]}))

    def _write_joint(self, xml_parent: Any, joint: yourdfpy.Joint) -> None:
        super()._write_joint(xml_parent, joint)
        for part, write in ((joint.calibration, self._write_calibration),
                            (joint.mimic, self._write_mimic),
                            (joint.safety_controller, self._write_safety_controller)):
            if part is not None:
                write(xml_parent[-1], part)


def _number(value: float) -> str:
    """The shortest text of a double that reads back to it; integers without ``.0``."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def _tidy(element: ET.Element) -> None:
    """Numbers in their shortest form (yourdfpy writes ``str(float)``: ``100.0``)."""
    if element.tag != "origin":  # an origin is written as it was read
        for key in NUMBERS.get(element.tag, {}):
            text = element.get(key)
            if text == "None":  # yourdfpy writes an absent calibration value so
                del element.attrib[key]
            elif text is not None:
                element.set(key, " ".join(_number(float(v)) for v in text.split()))


def read_urdf(path: Path) -> UrdfDoc:
    """A URDF file read by yourdfpy, after a DTD and malformed XML have been refused.

    Raises:
        ModelError: unreadable, larger than :data:`MAX_URDF_BYTES`, not XML (the message gives
            line and column, not the text), a DTD, a root other than ``<robot>``, an element
            yourdfpy cannot read (named), or two links or two joints of one name.
    """
    root = _parse_xml(path)
    name = root.get("name")
    if not name:
        raise ModelError(f"{path}: <robot> has no name")
    robot = yourdfpy.Robot(name=name)
    origins: dict[int, tuple[np.ndarray, str, str]] = {}
    readers: dict[str, tuple[list[Any], Callable[[ET.Element], Any]]] = {
        "link": (robot.links, yourdfpy.URDF._parse_link),
        "joint": (robot.joints, yourdfpy.URDF._parse_joint),
        "material": (robot.materials, yourdfpy.URDF._parse_material),
    }
    for element in root:
        if element.tag not in readers:
            continue  # gazebo, transmission, ros2_control...: not part of the model
        items, parse = readers[element.tag]
        where = f"{path}: {_describe(element)}"
        problem = _unreadable(element)
        if problem is not None:
            raise ModelError(f"{where}: {problem}")
        try:
            item = parse(element)
        except (KeyError, ValueError, TypeError, AttributeError, IndexError) as err:
            raise ModelError(f"{where}: yourdfpy cannot read it ({type(err).__name__})"
                             ) from err
        for node, origin in _origins(element, item):
            if node is not None and origin is not None:
                origins[id(origin)] = (origin, node.get("xyz", "0 0 0"), node.get("rpy", "0 0 0"))
        items.append(item)
    doc = UrdfDoc(path, yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False,
                                      filename_handler=yourdfpy.filename_handler_null), origins)
    _check_names(doc)
    return doc


def validate(doc: UrdfDoc) -> None:
    """Validate every link and joint as yourdfpy does (names, types, limits, geometry).

    Raises:
        ModelError: the first element yourdfpy finds wrong, named, with yourdfpy's reason.
    """
    urdf = doc.urdf
    checks = [(f"link '{link.name}'", urdf._validate_link, link) for link in doc.robot.links]
    checks += [(f"joint '{j.name}'", urdf._validate_joint, j) for j in doc.robot.joints]
    for where, check, item in checks:
        urdf.clear_errors()
        check(item)
        if urdf.errors:
            raise ModelError(f"{doc.path}: {where}: {urdf.errors[0].msg}")
    urdf.clear_errors()


def _parse_xml(path: Path) -> ET.Element:
    """The ``<robot>`` element of a file of plain XML (no DTD), at most MAX_URDF_BYTES long."""
    try:
        if not path.is_file() or path.stat().st_size > MAX_URDF_BYTES:
            raise ModelError(f"URDF {path}: not a regular file of at most "
                             f"{MAX_URDF_BYTES >> 20} MiB")
        data = path.read_bytes()
    except OSError as err:
        raise ModelError(f"cannot read URDF {path}: {err.strerror or err}") from err
    scan = expat.ParserCreate()

    def refuse(*_: object) -> None:
        raise ModelError(f"{path}: a URDF with a DTD (<!DOCTYPE> or <!ENTITY>) is not "
                         "accepted; write the values out")

    scan.StartDoctypeDeclHandler = refuse
    scan.EntityDeclHandler = refuse
    try:
        scan.Parse(data, True)
        root = ET.fromstring(data)  # comments and processing instructions are dropped
    except expat.ExpatError as err:
        raise ModelError(f"cannot parse URDF {path}: not well-formed XML at line "
                         f"{err.lineno}, column {err.offset}") from err
    except ET.ParseError as err:
        raise ModelError(f"cannot parse URDF {path}: not well-formed XML at line "
                         f"{err.position[0]}, column {err.position[1]}") from err
    if root.tag != "robot":
        raise ModelError(f"{path} is not a URDF: root element {_tag(root)}, expected <robot>")
    return root


def _tag(element: ET.Element) -> str:
    """``<tag>`` of a URDF element; any other as "an unknown element" (its text not echoed)."""
    return f"<{element.tag}>" if element.tag in KNOWN_TAGS else "an unknown element"


def _describe(element: ET.Element) -> str:
    name = element.get("name")
    if name is None:
        return f"a <{element.tag}> without a name"
    return f"{element.tag} '{name if len(name) <= 80 else name[:77] + '...'}'"


def _unreadable(element: ET.Element) -> str | None:
    """Why yourdfpy could not read ``element`` faithfully (None: it can), without its text."""
    for end in ("parent", "child") if element.tag == "joint" else ():
        node = element.find(end)
        if node is None or not node.get("link"):
            return f"has no <{end} link=...>"
    for node in element.iter():
        if node.tag in ("visual", "collision") and node.find("geometry") is None:
            return f"a <{node.tag}> has no <geometry>"
        if node.tag == "geometry" and (len(node) == 0 or node[0].tag not in SHAPES):
            what = "nothing" if len(node) == 0 else _tag(node[0])
            return (f"a <geometry> holds {what}; yourdfpy reads <box>, <cylinder>, <sphere> "
                    "and <mesh>")
        for key in REQUIRED.get(node.tag, ()):
            if node.get(key) is None:
                return f"<{node.tag}> has no {key}"
        for key, count in NUMBERS.get(node.tag, {}).items():
            problem = _not_numbers(node.get(key), count)
            if problem is not None:
                return f"<{node.tag} {key}> {problem}"
    return None


def _not_numbers(text: str | None, count: int) -> str | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        return "is not a number" if count == 1 else "is not numbers"
    if count and len(values) != count:
        return f"is not {count} numbers" if count > 1 else "is not one number"
    return None


def _origins(element: ET.Element, item: Any) -> Iterator[tuple[ET.Element | None, Any]]:
    if isinstance(item, yourdfpy.Joint):
        yield element.find("origin"), item.origin
    elif isinstance(item, yourdfpy.Link):
        if item.inertial is not None:
            yield element.find("inertial/origin"), item.inertial.origin
        for tag, parts in (("visual", item.visuals), ("collision", item.collisions)):
            for node, part in zip(element.findall(tag), parts, strict=True):
                yield node.find("origin"), part.origin


def _check_names(doc: UrdfDoc) -> None:
    """Link and joint names are unique, and every joint joins two links of the file."""
    for kind, items in (("link", doc.robot.links), ("joint", doc.robot.joints)):
        seen: set[str] = set()
        for item in items:
            if item.name in seen:
                raise ModelError(f"{doc.path}: two {kind}s are named '{item.name}'; URDF "
                                 f"{kind} names are unique")
            seen.add(item.name)
    links = {link.name for link in doc.robot.links}
    for joint in doc.robot.joints:
        for end in ("parent", "child"):
            if getattr(joint, end) not in links:
                raise ModelError(f"{doc.path}: joint '{joint.name}': its {end} link "
                                 f"'{getattr(joint, end)}' is not a link of the URDF")
