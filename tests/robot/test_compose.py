"""Composing satellite + stock arm into a chaser URDF that load_chaser accepts."""

from __future__ import annotations

import importlib.util
import math
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ffplan.cli import main
from ffplan.errors import ModelError
from ffplan.robot import example_robot_data_dir, load_chaser, models_dir
from ffplan.robot.compose import SatelliteBody, arm_urdf, compose_chaser, urdf_mass

ROBOTS = example_robot_data_dir()
pytestmark = pytest.mark.skipif(ROBOTS is None, reason="example-robot-data not installed")

FRONT = {"mount_xyz": (0.5, 0.0, 0.0), "mount_rpy": (0.0, math.pi / 2, 0.0)}
BODY = SatelliteBody(mass=100.0, size=(1.0, 0.8, 0.6))

# arm -> (URDF under example-robot-data's robots/, arm joints, end-effector frame)
ARMS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", 6, "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", 7, "panda_hand_tcp"),
    "z1": ("z1_description/urdf/z1.urdf", 6, "gripperStator"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", 7, "link_eef"),
}

# Satellite masses documented in models/README.md (kg) and the bundled end-effector frames.
BUNDLED = {"ur5_chaser": (170.0, 6, "tool0"), "panda_chaser": (140.0, 7, "panda_hand_tcp")}


def link_masses(path: Path) -> float:
    root = ET.parse(path).getroot()
    return sum(float(m.get("value", "0")) for m in root.findall("link/inertial/mass"))


def check_collision_meshes(chaser, urdf: Path) -> None:
    declared = ET.parse(urdf).getroot().findall("link/collision/geometry/mesh")
    objects = chaser.collision_model.geometryObjects
    meshes = [o for o in objects if "BVH" in type(o.geometry).__name__]
    assert len(meshes) == len(declared) > 0
    for obj in meshes:
        assert Path(obj.meshPath).is_file(), obj.meshPath
    for mesh in declared:
        name = mesh.get("filename", "")
        assert name.startswith("package://") or (urdf.parent / name).is_file(), name


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_compose_known_arm(arm: str, tmp_path: Path) -> None:
    rel, dof, frame = ARMS[arm]
    out = compose_chaser(arm, tmp_path / f"{arm}.urdf", satellite=BODY, **FRONT)
    chaser = load_chaser(out, end_effector=frame, load_visuals=False)

    assert chaser.base == "free-flyer"
    assert chaser.n_joints == dof
    assert np.all(np.isfinite(chaser.lower_limits)) and np.all(np.isfinite(chaser.upper_limits))
    assert chaser.model.existFrame(frame)
    assert chaser.total_mass == pytest.approx(BODY.mass + link_masses(ROBOTS / rel), abs=1e-9)
    check_collision_meshes(chaser, out)

    root = ET.parse(out).getroot()
    first = root.find("link")
    assert first is not None and first.get("name") == "satellite"
    assert first.find("inertial/mass").get("value") == "100"
    ixx, iyy, izz = (float(first.find("inertial/inertia").get(k)) for k in ("ixx", "iyy", "izz"))
    assert (ixx, iyy, izz) == pytest.approx((100 / 12 * 1.0, 100 / 12 * 1.36, 100 / 12 * 1.64))
    mount = next(j for j in root.findall("joint") if j.get("name") == "arm_mount")
    assert mount.get("type") == "fixed" and mount.find("parent").get("link") == "satellite"
    assert all(j.get("type") != "continuous" for j in root.findall("joint"))

    # The arm base sits on the +x face, its z-axis along the satellite's +x.
    data = chaser.model.createData()
    pin.framesForwardKinematics(chaser.model, data, chaser.neutral_q())
    base = data.oMf[chaser.model.getFrameId(mount.find("child").get("link"))]
    assert base.translation == pytest.approx([0.5, 0.0, 0.0], abs=1e-9)
    assert base.rotation[:, 2] == pytest.approx([1.0, 0.0, 0.0], abs=1e-9)


def test_panda_fingers_frozen_by_default_and_on_request(tmp_path: Path) -> None:
    out = compose_chaser("panda", tmp_path / "p.urdf", satellite=BODY, **FRONT)
    joints = {j.get("name"): j for j in ET.parse(out).getroot().findall("joint")}
    assert joints["panda_finger_joint1"].get("type") == "fixed"
    assert joints["panda_finger_joint2"].find("mimic") is None

    free = compose_chaser("panda", tmp_path / "f.urdf", satellite=BODY, freeze_joints=[])
    with pytest.raises(ModelError, match="joint 'panda_finger_joint2' mimics another joint"):
        load_chaser(free, load_visuals=False)  # issue 20: a mimic joint is refused, not ignored
    one = compose_chaser("panda", tmp_path / "o.urdf", freeze_joints=["panda_finger_joint2"])
    assert load_chaser(one, load_visuals=False).n_joints == 8
    some = ["panda_joint7", "panda_finger_joint1", "panda_finger_joint2"]
    six = compose_chaser("panda", tmp_path / "s.urdf", freeze_joints=some)
    assert load_chaser(six, load_visuals=False).n_joints == 6
    with pytest.raises(ModelError, match="panda_joint1"):
        compose_chaser("panda", tmp_path / "x.urdf", freeze_joints=["no_such_joint"])


def test_continuous_joint_and_relative_mesh(tmp_path: Path) -> None:
    (tmp_path / "src" / "meshes").mkdir(parents=True)
    shutil.copy(ROBOTS / "ur_description/meshes/ur5/collision/base.stl", tmp_path / "src/meshes")
    urdf = tmp_path / "src" / "toy.urdf"
    urdf.write_text(
        """<robot name="toy">
  <link name="world"/>
  <joint name="fix" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/></joint>
  <link name="base"><inertial><mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0"
    izz="1"/></inertial></link>
  <joint name="spin" type="continuous"><parent link="base"/><child link="tip"/>
    <axis xyz="0 0 1"/></joint>
  <link name="tip"><inertial><mass value="0.5"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1"
    iyz="0" izz="0.1"/></inertial>
    <collision><geometry><mesh filename="meshes/base.stl"/></geometry></collision></link>
</robot>"""
    )
    with pytest.raises(ModelError, match="lies outside .*out, the folder of the chaser URDF"):
        compose_chaser(urdf, tmp_path / "out" / "toy_chaser.urdf", satellite=BODY)
    out = compose_chaser(urdf, tmp_path / "toy_chaser.urdf", satellite=BODY)
    assert 'filename="src/meshes/base.stl"' in out.read_text()  # relative: the folder moves
    chaser = load_chaser(out, load_visuals=False)
    assert chaser.joint_names == ["spin"]
    assert chaser.lower_limits[0] == pytest.approx(-2 * math.pi)
    assert chaser.upper_limits[0] == pytest.approx(2 * math.pi)
    assert chaser.total_mass == pytest.approx(102.5)
    check_collision_meshes(chaser, out)
    # The massless "world" root is dropped; its fixed joint folds into the default mount (+z face).
    names = {link.get("name") for link in ET.parse(out).getroot().findall("link")}
    assert "world" not in names
    data = chaser.model.createData()
    pin.framesForwardKinematics(chaser.model, data, chaser.neutral_q())
    assert data.oMf[chaser.model.getFrameId("base")].translation == pytest.approx([0, 0, 0.4])


def test_errors(tmp_path: Path) -> None:
    with pytest.raises(ModelError, match=r"unknown arm 'ur6'.*panda.*ur5"):
        compose_chaser("ur6", tmp_path / "x.urdf")
    with pytest.raises(ModelError, match="not found"):
        compose_chaser(tmp_path / "missing.urdf", tmp_path / "x.urdf")
    with pytest.raises(ModelError, match="mass"):
        SatelliteBody(mass=-1.0)
    with pytest.raises(ModelError, match="inertia"):
        SatelliteBody(inertia=(1.0, 0.0, 1.0))



LINK = '<link name="{}"><inertial><mass value="1"/></inertial></link>'
JOINT = '<joint name="{}" type="{}"><parent link="{}"/><child link="{}"/></joint>'


@pytest.mark.parametrize(
    ("body", "match"),
    [
        (LINK.format("satellite"), "already has a link 'satellite'"),
        (LINK.format("a") + LINK.format("b"), r"exactly one root link, found \['a', 'b'\]"),
        (LINK.format("a") + LINK.format("b") + JOINT.format("j", "floating", "a", "b"),
         "j' of .* is floating"),
        (LINK.format("a") + '<joint name="j" type="fixed"><parent link="a"/></joint>',
         "has no <child link"),
        (LINK.format("a") + '<link name="b"><collision><geometry><capsule radius="1" '
         'length="1"/></geometry></collision></link>' + JOINT.format("j", "fixed", "a", "b"),
         "link 'b': a <geometry> holds <capsule>; yourdfpy reads"),
        (LINK.format("a") + JOINT.format("j", "fixed", "a", "ghost"),
         "joint 'j': its child link 'ghost' is not a link of the URDF"),
    ],
)
def test_arm_structure_errors(body: str, match: str, tmp_path: Path) -> None:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(f'<robot name="arm">{body}</robot>')
    with pytest.raises(ModelError, match=match):
        compose_chaser(urdf, tmp_path / "x.urdf")
    assert not (tmp_path / "x.urdf").exists()

@pytest.mark.parametrize("name", sorted(BUNDLED))
def test_bundled_chasers(name: str) -> None:
    mass, dof, frame = BUNDLED[name]
    urdf = models_dir() / f"{name}.urdf"
    chaser = load_chaser(name, load_visuals=False)
    assert chaser.n_joints == dof
    assert chaser.end_effector_frame == frame and chaser.model.existFrame(frame)
    root = ET.parse(urdf).getroot()
    satellite = root.find("link")
    assert satellite.get("name") == "satellite"
    assert float(satellite.find("inertial/mass").get("value")) == mass
    assert float(satellite.find("inertial/inertia").get("izz")) == pytest.approx(mass / 6)
    assert chaser.total_mass == pytest.approx(link_masses(urdf))
    assert load_chaser(urdf, load_visuals=False).n_joints == dof
    check_collision_meshes(chaser, urdf)
    readme = (models_dir() / "README.md").read_text(encoding="utf-8")
    assert f"{mass:g} kg" in readme


def _model_numbers(path: Path) -> dict[str, object]:
    """Every number Pinocchio builds from a URDF: placements, inertias, limits, geometry."""
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    geometry = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION,
                                     package_dirs=[str(path.parent), str(models_dir()),
                                                   str(ROBOTS)])
    return {
        "frames": [(f.name, f.type.name, f.parentJoint) for f in model.frames],
        "placements": np.array([p.homogeneous for p in model.jointPlacements]),
        "frame_placements": np.array([f.placement.homogeneous for f in model.frames]),
        "inertias": np.array([i.toDynamicParameters() for i in model.inertias]),
        "limits": np.array([model.lowerPositionLimit, model.upperPositionLimit]),
        "effort_velocity": np.r_[model.effortLimit, model.velocityLimit],
        "geometry": [(o.name, o.parentJoint, Path(o.meshPath).name, tuple(o.meshScale))
                     for o in geometry.geometryObjects],
        "geometry_placements": np.array([o.placement.homogeneous
                                         for o in geometry.geometryObjects]),
    }


@pytest.mark.parametrize("name", ["ur5_chaser", "panda_chaser", "xarm7_chaser", "ur10_chaser",
                                  "z1_chaser"])
def test_composing_again_gives_the_bundled_model_bit_for_bit(name: str, tmp_path: Path) -> None:
    """yourdfpy writes the composed file; Pinocchio builds the very numbers of the committed one.

    The bundled chasers were written by the ElementTree composer before yourdfpy: origins keep
    their source text, the satellite's values their 12 digits, so no placement moves by a bit.
    """
    spec = importlib.util.spec_from_file_location("build_chasers",
                                                  models_dir() / "build_chasers.py")
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    arm = build.CHASERS[name][0]
    body = build.satellite_for(urdf_mass(arm_urdf(arm)))
    out = compose_chaser(arm, tmp_path / f"{name}.urdf", satellite=body,
                         mount_xyz=build.MOUNT_XYZ, mount_rpy=build.MOUNT_RPY, name=name)
    new, old = _model_numbers(out), _model_numbers(models_dir() / f"{name}.urdf")
    for key, value in old.items():
        if isinstance(value, np.ndarray):
            assert np.array_equal(new[key], value), key
        else:
            assert new[key] == value, key


def test_compose_cli_names_the_element_yourdfpy_cannot_read(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``ffplan compose`` of an arm yourdfpy rejects: exit 2, one line naming file and element."""
    urdf = tmp_path / "arm.urdf"
    urdf.write_text('<robot name="arm">' + LINK.format("a") + LINK.format("b")
                    + JOINT.format("j", "revolute", "a", "b").replace(
                        "</joint>", '<axis xyz="0 0 one"/></joint>') + "</robot>")
    capsys.readouterr()
    assert main(["compose", "--arm", str(urdf), "-o", str(tmp_path / "x.urdf")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "arm.urdf: joint 'j': <axis xyz> is not numbers" in err[0], err
    assert not (tmp_path / "x.urdf").exists()
