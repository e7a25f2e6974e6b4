"""The URDF layer on yourdfpy: what it reads it writes back, and Pinocchio builds the same model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ffplan.errors import ModelError
from ffplan.robot import example_robot_data_dir, models_dir
from ffplan.robot.compose import KNOWN_ARMS
from ffplan.robot.mesh_refs import mesh_refs
from ffplan.robot.urdf_doc import read_urdf

ROBOTS = example_robot_data_dir()
FILES = sorted(models_dir().glob("*.urdf")) + (
    [ROBOTS / arm.urdf for arm in KNOWN_ARMS.values()] if ROBOTS is not None else [])


def _numbers(model: pin.Model) -> dict[str, np.ndarray]:
    return {"placements": np.array([p.homogeneous for p in model.jointPlacements]),
            "frames": np.array([f.placement.homogeneous for f in model.frames]),
            "inertias": np.array([i.toDynamicParameters() for i in model.inertias]),
            "limits": np.r_[model.lowerPositionLimit, model.upperPositionLimit,
                            model.effortLimit, model.velocityLimit, model.damping,
                            model.friction]}


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_written_urdf_reads_back_and_builds_the_same_model(path: Path, tmp_path: Path) -> None:
    """yourdfpy's writer, origins kept as text: the same robot, the same Pinocchio numbers."""
    doc = read_urdf(path)
    text = doc.to_xml()
    (tmp_path / path.name).write_text(text)
    again = read_urdf(tmp_path / path.name)
    assert again.robot == doc.robot  # yourdfpy's own equality: links, joints, materials
    assert [j.mimic for j in again.robot.joints] == [j.mimic for j in doc.robot.joints]
    old = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    new = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    assert list(new.names) == list(old.names)
    assert [f.name for f in new.frames] == [f.name for f in old.frames]
    for key, value in _numbers(old).items():
        assert np.array_equal(_numbers(new)[key], value), key


def test_reading_opens_no_mesh(tmp_path: Path) -> None:
    """No scene graph, no mesh loaded: a mesh is first touched by mesh_refs, which confines it."""
    urdf = (models_dir() / "paper_planar_2dof.urdf").read_text().replace(
        '<box size="0.5 0.5 0.1"/>', '<mesh filename="/nonexistent/part.stl"/>', 1)
    (tmp_path / "arm.urdf").write_text(urdf)
    doc = read_urdf(tmp_path / "arm.urdf")
    assert doc.robot.links[0].visuals[0].geometry.mesh.filename == "/nonexistent/part.stl"
    with pytest.raises(ModelError, match="link 'satellite': mesh '/nonexistent/part.stl' not "):
        mesh_refs(doc, [str(tmp_path)])


def test_malformed_xml_is_not_recovered(tmp_path: Path) -> None:
    """yourdfpy's own loader would fall back to a recovering parser: ffplan refuses first."""
    text = (models_dir() / "paper_planar_2dof.urdf").read_text()
    (tmp_path / "arm.urdf").write_text(text.replace("</link>", "</lnk>", 1))
    with pytest.raises(ModelError, match=r"not well-formed XML at line \d+, column \d+"):
        read_urdf(tmp_path / "arm.urdf")
