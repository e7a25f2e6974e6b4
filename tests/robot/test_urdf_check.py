"""Custom URDFs that Pinocchio accepts but no satellite arm is: refused before planning, exit 2.

Issue 20: a mesh named ``/etc/passwd`` was copied into the run directory (item 6); ``izz="inf"``,
negative inertias, massless moving links and ``<mimic>`` joints were planned as successes
(items 9, 13); continuous, floating, zero-axis and fixed-only URDFs were reported as
``[start] base_attitude`` (item 15); a DTD was refused only after planning (item 15); a
one-triangle collision mesh ended in an internal error (item 13); the composed Z1's tool frame
``gripperStator`` (a joint and a link) ended in "several frames match" (item 17).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from tests.meshes import CUBE_OBJ, TRIANGLE_OBJ, collada
from tests.scenarios import PLANAR_JOINT_GOAL

from ffplan.cli import main
from ffplan.errors import ModelError
from ffplan.robot import load_chaser
from ffplan.robot.bundled import example_robot_data_dir
from ffplan.robot.urdf_check import MAX_URDF_BYTES

ROOT = Path(__file__).resolve().parents[2]
URDF = (ROOT / "models" / "paper_planar_2dof.urdf").read_text()
SCENARIO = PLANAR_JOINT_GOAL.replace("ROBOT", 'urdf = "arm.urdf"')
SAT_VISUAL = '<visual>\n      <geometry><box size="0.5 0.5 0.1"/></geometry>'
SAT_COLLISION = '<collision>\n      <geometry><box size="0.5 0.5 0.1"/></geometry>'
LINK_1_INERTIAL = URDF[URDF.index("<inertial>", URDF.index('<link name="link_1">')):
                       URDF.index("</inertial>", URDF.index('<link name="link_1">')) + 11]
SECRET = "password=hunter2"


def _plan(tmp_path: Path, urdf: str, capsys: pytest.CaptureFixture[str],
          scenario: str = SCENARIO) -> str:
    """``ffplan plan`` of the scenario on ``urdf``: exit 2, one line, nothing written."""
    (tmp_path / "arm.urdf").write_text(urdf)
    (tmp_path / "s.toml").write_text(scenario)
    capsys.readouterr()
    assert main(["plan", str(tmp_path / "s.toml"), "-o", str(tmp_path / "run"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert not (tmp_path / "run").exists()
    assert SECRET not in err[0] and "Traceback" not in err[0]
    return err[0]


def _edit(old: str, new: str) -> str:
    assert URDF.count(old) >= 1, old
    return URDF.replace(old, new, 1)


def _mesh(uri: str, where: str = SAT_VISUAL) -> str:
    tag = where.split(">")[0] + ">"
    return _edit(where, f'{tag}\n      <geometry><mesh filename="{uri}"/></geometry>')


@pytest.mark.parametrize("uri", ["/etc/passwd", "file:///etc/passwd", "../outside/key.obj",
                                 "package://../../../../../../../../etc/passwd"])
def test_a_mesh_outside_the_urdf_folder_is_refused_not_copied(
        tmp_path: Path, uri: str, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "outside").mkdir()
    (tmp_path / "outside" / "key.obj").write_text(CUBE_OBJ)
    here = tmp_path / "here"
    here.mkdir()
    err = _plan(here, _mesh(uri), capsys)
    assert "link 'satellite'" in err and uri in err and "outside the URDF's folder" in err


def test_a_symlinked_mesh_that_leaves_the_folder_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "secret.obj").write_text(CUBE_OBJ)
    here = tmp_path / "here"
    here.mkdir()
    (here / "part.obj").symlink_to(tmp_path / "secret.obj")
    assert "outside the URDF's folder" in _plan(here, _mesh("part.obj"), capsys)


@pytest.mark.parametrize("name, content, expect", [
    ("key.stl", SECRET + "\n", "not a mesh"),
    ("key.obj", SECRET + "\n", "not a mesh"),
    ("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "no triangle of finite"),
    ("key.txt", CUBE_OBJ, "not an STL, OBJ or DAE file"),
])
def test_a_file_that_is_not_a_mesh_is_refused(tmp_path: Path, name: str, content: str,
                                              expect: str, capsys: pytest.CaptureFixture[str]
                                              ) -> None:
    (tmp_path / name).write_text(content)
    err = _plan(tmp_path, _mesh(name), capsys)
    assert "link 'satellite'" in err and name in err and expect in err


def test_a_collada_mesh_naming_images_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A replay embeds every image a DAE names: ``/home/me/.ssh/id_rsa`` as a texture leaked."""
    (tmp_path / "secret.txt").write_text(SECRET)
    (tmp_path / "part.dae").write_text(collada(str(tmp_path / "secret.txt")))
    err = _plan(tmp_path, _mesh("part.dae"), capsys)
    assert "mesh 'part.dae' names image files" in err
    (tmp_path / "part.dae").write_text(collada())  # the same mesh without images is planned
    (tmp_path / "arm.urdf").write_text(_mesh("part.dae"))
    assert load_chaser(tmp_path / "arm.urdf", load_visuals=True).visual_model.ngeoms == 3


@pytest.mark.parametrize("scale", ["1 1 0", "1 nan 1", "2"])
def test_a_collision_mesh_of_zero_or_bad_scale_is_refused(
        tmp_path: Path, scale: str, capsys: pytest.CaptureFixture[str]) -> None:
    """``scale="1 1 0"`` on a collision mesh crashed the process (SIGSEGV in the convex hull)."""
    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    urdf = _mesh("cube.obj", SAT_COLLISION).replace('filename="cube.obj"',
                                                    f'filename="cube.obj" scale="{scale}"')
    assert "mesh 'cube.obj': scale must be three finite numbers" in _plan(tmp_path, urdf, capsys)


@pytest.mark.parametrize("shape, expect", [
    ('<cylinder radius="0" length="0"/>', "<cylinder radius> must be a finite number > 0"),
    ('<box size="0 0 0"/>', "<box size> must be 3 finite numbers > 0"),
    ('<box size="nan 1 1"/>', "<box size> must be 3 finite numbers > 0"),
    ('<sphere radius="-1"/>', "<sphere radius> must be a finite number > 0"),
])
def test_a_degenerate_collision_shape_is_refused(
        tmp_path: Path, shape: str, expect: str, capsys: pytest.CaptureFixture[str]) -> None:
    """A zero cylinder crashed the process (SIGSEGV); a NaN box was planned with."""
    urdf = _edit(SAT_COLLISION, f"<collision>\n      <geometry>{shape}</geometry>")
    assert f"link 'satellite': {expect}" in _plan(tmp_path, urdf, capsys)


def test_a_one_triangle_collision_mesh_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "tri.obj").write_text(TRIANGLE_OBJ)
    err = _plan(tmp_path, _mesh("tri.obj", SAT_COLLISION), capsys)
    assert "[robot] urdf" in err and "tri.obj" in err and "flat" in err


def _no_inertial(link: str) -> str:
    start = URDF.index(f'<link name="{link}">')
    a, b = URDF.index("<inertial>", start), URDF.index("</inertial>", start) + len("</inertial>")
    return URDF[:a] + URDF[b:]


@pytest.mark.parametrize("urdf, expect", [
    (_edit('izz="0.135"', 'izz="inf"'), "link 'link_1' <inertia>: izz is not finite"),
    (_edit('izz="0.135"', 'izz="nan"'), "izz is not finite"),
    (_edit('izz="0.135"', 'izz="-0.135"'), "not positive semi-definite"),
    (_edit('iyy="0.135" iyz="0" izz="0.135"', 'iyy="0.135" iyz="0" izz="5"'),
     "triangle inequality"),
    (_edit('<mass value="4.5"/>', '<mass value="-4.5"/>'), "link 'link_1': negative mass"),
    (_edit('<mass value="4.5"/>', '<mass value="1e30"/>'), "a mass of 1e+30 kg; at most 1e+09 kg"),
    (_edit('iyy="0.135" iyz="0" izz="0.135"', 'iyy="1e300" iyz="0" izz="1e300"'),
     "a principal moment of 1e+300 kg·m²; at most 1e+12"),
    (_edit('<mass value="4.5"/>', '<mass value="1e999"/>'), "not finite"),
    (_edit('<mass value="4.5"/>', '<mass value="heavy"/>'), "not a number"),
    (_edit(LINK_1_INERTIAL, '<inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" '
                            'iyy="0" iyz="0" izz="0"/></inertial>'),
     "joint 'joint_1' moves link 'link_1'"),
    (_edit('<mass value="4.5"/>', '<mass value="0"/>'), "which has no mass"),
    (_no_inertial("link_1"), "joint 'joint_1' moves link 'link_1'"),
    (_no_inertial("link_2"), "joint 'joint_2' moves link 'link_2'"),
])
def test_unphysical_inertias_are_refused(tmp_path: Path, urdf: str, expect: str,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    err = _plan(tmp_path, urdf, capsys)
    assert "[robot] urdf" in err and expect in err


JOINT_2 = '<joint name="joint_2" type="revolute">'
AXIS_2 = '<axis xyz="0 0 1"/>\n    <limit lower="-2.9670597283903604"'


@pytest.mark.parametrize("urdf, expect", [
    (_edit(JOINT_2, '<joint name="joint_2" type="continuous">'), "joint 'joint_2' is continuous"),
    (_edit(JOINT_2, '<joint name="joint_2" type="floating">'), "joint 'joint_2' is floating"),
    (_edit(JOINT_2, '<joint name="joint_2" type="planar">'), "joint 'joint_2' is planar"),
    (_edit(JOINT_2, '<joint name="joint_2">'), "joint 'joint_2' has no type"),
    (_edit(AXIS_2, '<axis xyz="0 0 0"/>\n    <limit lower="-2.9670597283903604"'),
     "joint 'joint_2': <axis xyz> must be three finite numbers, not all zero"),
    (URDF.replace('type="revolute"', 'type="fixed"'), "has no movable joint"),
    (_edit(AXIS_2, '<mimic joint="joint_1"/>' + AXIS_2), "joint 'joint_2' mimics another"),
    (_edit('<robot name="paper_planar_2dof">',
           '<!DOCTYPE robot [<!ENTITY m "4.5">]>\n<robot name="paper_planar_2dof">'
           ).replace('<mass value="4.5"/>', '<mass value="&m;"/>'), "with a DTD"),
    (_edit("</robot>", "<robot"), "not well-formed XML at line"),
])
def test_joints_ffplan_cannot_plan_are_named(tmp_path: Path, urdf: str, expect: str,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    err = _plan(tmp_path, urdf, capsys)
    assert "[robot] urdf" in err and "arm.urdf" in err and expect in err
    assert "base_attitude" not in err


LIMIT_2 = ('<limit lower="-2.9670597283903604" upper="2.6179938779914944" effort="100"'
           ' velocity="10"/>')


@pytest.mark.parametrize("urdf, expect", [
    # yourdfpy reads <box>, <cylinder>, <sphere> and <mesh>; urdfdom drops a capsule's visual
    (_edit('<box size="0.5 0.5 0.1"/>', '<capsule radius="0.1" length="0.2"/>'),
     "link 'satellite': a <geometry> holds <capsule>; yourdfpy reads <box>"),
    (_edit('<box size="0.5 0.5 0.1"/>', f'<{SECRET.replace("=", "_")}/>'),
     "link 'satellite': a <geometry> holds an unknown element"),
    (_edit('<geometry><box size="0.5 0.5 0.1"/></geometry>', ""),
     "link 'satellite': a <visual> has no <geometry>"),
    (_edit('<axis xyz="0 0 1"/>\n    <limit lower="-2.9670597283903604"',
           f'<axis xyz="{SECRET}"/>\n    <limit lower="-2.9670597283903604"'),
     "joint 'joint_2': <axis xyz> is not numbers"),
    (_edit('<origin xyz="0.6 0 0" rpy="0 0 0"/>', '<origin xyz="0.6 0" rpy="0 0 0"/>'),
     "joint 'joint_2': <origin xyz> is not 3 numbers"),
    (_edit('<mass value="4.5"/>', f'<mass value="{SECRET}"/>'),
     "link 'link_1': <mass value> is not a number"),
    # yourdfpy would read a missing ixx as 1 kg m^2, urdfdom drops the whole <inertial>
    (_edit('<inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.135"', '<inertia ixy="0" ixz="0" '
           'iyy="0.135"'), "link 'link_1': <inertia> has no ixx"),
    (_edit('<inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.135" iyz="0" izz="0.135"/>', ""),
     "link 'link_1': <inertial> has no <inertia>"),
    (_edit('<child link="link_2"/>', ""), "joint 'joint_2': has no <child link=...>"),
    (_edit('<child link="link_2"/>', '<child link="nowhere"/>'),
     "joint 'joint_2': its child link 'nowhere' is not a link of the URDF"),
    (_edit('<link name="link_2">', '<link name="link_1">'), "two links are named 'link_1'"),
    (_edit(JOINT_2, '<joint name="joint_1" type="revolute">'), "two joints are named 'joint_1'"),
    (_edit(LIMIT_2, ""), "joint 'joint_2': The <limit> of a (prismatic, revolute) joint is"),
    (_edit(LIMIT_2, LIMIT_2.replace(' velocity="10"', "")),
     "joint 'joint_2': Tag <limit> of joint is missing attribute 'velocity'"),
    (_edit(JOINT_2, '<joint name="joint_2" type="screw">'),
     "joint 'joint_2' is of a type URDF does not have"),
    (_edit('<robot name="paper_planar_2dof">', "<robot>"), "<robot> has no name"),
])
def test_elements_yourdfpy_cannot_read_are_named(tmp_path: Path, urdf: str, expect: str,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """yourdfpy reads the URDF: what it cannot read, or would read as something else, is exit 2
    naming the file and the element (never echoing its text)."""
    err = _plan(tmp_path, urdf, capsys)
    assert "[robot] urdf" in err and "arm.urdf" in err and expect in err


def test_a_joint_and_its_link_of_one_name_plan_with_the_link_frame(tmp_path: Path) -> None:
    """A fixed joint and its child link may share a name (Z1's gripperStator): the link's frame
    is the tool frame, as Pinocchio numbers the frames of the URDF yourdfpy checked."""
    urdf = URDF.replace('<joint name="end_effector_joint" type="fixed">',
                        '<joint name="end_effector" type="fixed">')
    (tmp_path / "arm.urdf").write_text(urdf)
    chaser = load_chaser(tmp_path / "arm.urdf", end_effector="end_effector", load_visuals=False)
    frames = [f for f in chaser.model.frames if f.name == "end_effector"]
    assert [f.type.name for f in frames] == ["FIXED_JOINT", "BODY"]
    assert chaser.model.frames[chaser.ee_frame_id].type.name == "BODY"
    (tmp_path / "s.toml").write_text(SCENARIO.replace(
        'urdf = "arm.urdf"', 'urdf = "arm.urdf"\nend_effector = "end_effector"'))
    code = main(["plan", str(tmp_path / "s.toml"), "-o", str(tmp_path / "run"), "--quiet"])
    assert code in (0, 1) and (tmp_path / "run" / "model.urdf").is_file()


def test_refused_also_with_the_base_given(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """``[robot] base`` skips the base detection; the checks still run before planning."""
    scenario = SCENARIO.replace('urdf = "arm.urdf"', 'urdf = "arm.urdf"\nbase = "planar"')
    err = _plan(tmp_path, _edit('izz="0.135"', 'izz="inf"'), capsys, scenario)
    assert "izz is not finite" in err


def test_a_mesh_in_the_urdf_folder_is_accepted(tmp_path: Path) -> None:
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "cube.obj").write_text(CUBE_OBJ)
    (tmp_path / "arm.urdf").write_text(_mesh("parts/cube.obj", SAT_COLLISION))
    chaser = load_chaser(tmp_path / "arm.urdf", load_visuals=False)
    assert chaser.collision_model.ngeoms == 3


Z1_SCENARIO = """
name = "z1"
[robot]
urdf = "z1.urdf"
end_effector = "gripperStator"
[start]
joints = [0.0, 0.5, -0.5, 0.0, 0.0, 0.0]
base_attitude = [0.0, 0.0, 0.0]
[goal]
joints = [0.3, 0.9, -0.9, 0.3, 0.3, 0.3]
base_attitude = [0.01, 0.0, 0.0]
[tolerance]
end_effector = 0.01
base_attitude = 0.5
[planner]
n_vertices = 40
batch_size = 8
g_rrt = -0.09
exact_arrival = false
"""


@pytest.mark.slow
def test_composed_z1_plans_with_its_tool_frame(tmp_path: Path) -> None:
    """A fixed joint and its child link are both 'gripperStator': the link's frame is meant."""
    if example_robot_data_dir() is None:
        pytest.skip("needs example-robot-data")
    assert main(["compose", "--arm", "z1", "-o", str(tmp_path / "z1.urdf")]) == 0
    (tmp_path / "s.toml").write_text(Z1_SCENARIO)
    code = main(["plan", str(tmp_path / "s.toml"), "-o", str(tmp_path / "run"), "--quiet"])
    assert code in (0, 1)
    assert (tmp_path / "run" / "summary.json").is_file()
    chaser = load_chaser(tmp_path / "z1.urdf", end_effector="gripperStator", load_visuals=False)
    assert [f.name for f in chaser.model.frames].count("gripperStator") == 2
    frame = chaser.model.frames[chaser.ee_frame_id]
    assert frame.name == "gripperStator" and frame.type.name == "BODY"


@pytest.mark.parametrize("planner", ["optimize", "birrt"])
def test_a_planar_arm_on_a_free_flying_base_is_refused(
        tmp_path: Path, planner: str, capsys: pytest.CaptureFixture[str]) -> None:
    """paper_planar_2dof with base = "free-flyer": the optimizer hit a singular matrix (exit 3)."""
    scenario = PLANAR_JOINT_GOAL.replace(
        "ROBOT", 'model = "paper_planar_2dof"\nbase = "free-flyer"').replace(
        "base_attitude = [0.0]", "base_attitude = [0.0, 0.0, 0.0]").replace(
        "base_attitude = [0.01]", "base_attitude = [0.349, 0.0, 0.0]")
    (tmp_path / "s.toml").write_text(scenario)
    capsys.readouterr()
    argv = ["plan", str(tmp_path / "s.toml"), "-o", str(tmp_path / "run"), "--quiet",
            "--planner", planner]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "[robot] model" in err[0] and 'use base = "planar"' in err[0]
    assert not (tmp_path / "run").exists()


def test_a_urdf_past_the_size_limit_is_not_read(tmp_path: Path) -> None:
    big = tmp_path / "big.urdf"
    with open(big, "wb") as fh:
        fh.truncate(MAX_URDF_BYTES + 1)  # sparse: no disk used
    with pytest.raises(ModelError, match="not a regular file of at most 64 MiB"):
        load_chaser(big, base="free-flyer", load_visuals=False)
